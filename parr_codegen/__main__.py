from parr_codegen.cli import app

app(prog_name="parr-codegen")
