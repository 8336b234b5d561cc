"""The jinja2 templates (C sources, the calibration report), installed as the package `parr_codegen.templates`.

This folder sits at the top of the repository so the C is easy to find; pyproject.toml maps it into the package,
so an installed wheel carries it and `parr_codegen.templating` loads it through the import system.
"""
