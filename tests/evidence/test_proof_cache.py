"""The Gappa proof cache: a goal proven once (and, with certify, accepted by Coq) is answered from the cache when
the very same script comes again, with its .g and .v files written where the report points; a changed claim or
text is a different question and runs again; a refused goal is never stored, so it cannot turn into a hit."""

from __future__ import annotations

import dataclasses

from parr_codegen.evidence import gappa


def _dopl_script(lowered) -> gappa.Script:
    piece = lowered.function("parr_ik_dopl").pieces[0]
    (script,) = gappa.piece_scripts("parr_ik_dopl", piece.label, list(piece.ops), list(piece.outputs))
    return script


def _halved(script: gappa.Script) -> gappa.Script:
    return dataclasses.replace(script, claim=script.claim / 2,
                               text=script.text.replace(gappa.exact_literal(script.claim),
                                                        gappa.exact_literal(script.claim / 2)))


def test_a_proven_goal_is_answered_from_the_cache_the_second_time(gappa_tool, lowered, tmp_path):
    script = _dopl_script(lowered)
    cache = tmp_path / "cache"
    (first,) = gappa.run_all([script], tmp_path / "a", 1, False, cache)
    (second,) = gappa.run_all([script], tmp_path / "b", 1, False, cache)
    assert first.proven and not first.cached
    assert second.proven and second.cached and second.best == first.best
    assert (tmp_path / "b" / f"{script.name}.g").read_text() == script.text
    # without the cache, or with another claim, Gappa runs again
    (again,) = gappa.run_all([script], tmp_path / "c", 1, False)
    assert again.proven and not again.cached
    looser = dataclasses.replace(script, claim=script.claim * 2,
                                 text=script.text.replace(gappa.exact_literal(script.claim),
                                                          gappa.exact_literal(script.claim * 2)))
    (other,) = gappa.run_all([looser], tmp_path / "d", 1, False, cache)
    assert other.proven and not other.cached


def test_a_refused_goal_is_not_stored(gappa_tool, lowered, tmp_path):
    tight = _halved(_dopl_script(lowered))
    cache = tmp_path / "cache"
    for out in ("a", "b"):
        (result,) = gappa.run_all([tight], tmp_path / out, 1, False, cache)
        assert not result.proven and not result.cached
    assert not list(cache.glob("*.json"))


def test_a_certified_hit_carries_its_coq_proof(coq_tool, lowered, tmp_path):
    script = _dopl_script(lowered)
    cache = tmp_path / "cache"
    (first,) = gappa.run_all([script], tmp_path / "a", 1, True, cache)
    (second,) = gappa.run_all([script], tmp_path / "b", 1, True, cache)
    assert first.certified is True and second.cached and second.certified is True
    assert (tmp_path / "b" / f"{script.name}.v").read_text() == (tmp_path / "a" / f"{script.name}.v").read_text()
    # a cache filled without Coq answers nothing when Coq must check
    (plain,) = gappa.run_all([script], tmp_path / "c", 1, False, tmp_path / "plain")
    (checked,) = gappa.run_all([script], tmp_path / "d", 1, True, tmp_path / "plain")
    assert plain.proven and not checked.cached and checked.certified is True


def test_the_same_question_under_two_names_runs_once(gappa_tool, lowered, tmp_path):
    """parr_jacobian's l^2 goals are parr_ik's: one Gappa run answers both, and each keeps its own file."""
    script = _dopl_script(lowered)
    twin = dataclasses.replace(script, function="parr_twin")
    first, second = gappa.run_all([script, twin], tmp_path, 2, False)
    assert first.proven and second.proven and second.best == first.best
    assert second.script is twin and second.seconds == 0.0
    assert (tmp_path / f"{twin.name}.g").read_text() == (tmp_path / f"{script.name}.g").read_text()


def test_coq_checks_proofs_in_batches_and_tells_a_refusal_of_its_goal(coq_tool, lowered, tmp_path, monkeypatch):
    """Batched Coq checks (one library load for many proofs, each in its own module): two copies of one proof
    pass side by side; a batch holding a broken proof is checked proof by proof, so only that goal is refused."""
    script = _dopl_script(lowered)
    paths = []
    for name in ("a", "b"):
        (tmp_path / f"{name}.g").write_text(script.text)
        paths.append(tmp_path / f"{name}.g")
    assert gappa._certify_all(paths, tmp_path, 2) == [(True, ""), (True, "")]
    assert (tmp_path / "coq_batch_1.v").read_text().count("Require Import Gappa.Gappa_library.") == 1
    real = gappa._coq_proof

    def broken_b(path):
        text, why = real(path)
        if path.stem == "b":   # the last step of every lemma left out: Qed must refuse it
            text = text.replace("; finalize.", ".")
            path.with_suffix(".v").write_text(text)
        return text, why

    monkeypatch.setattr(gappa, "_coq_proof", broken_b)
    (ok_a, _), (ok_b, why_b) = gappa._certify_all(paths, tmp_path, 2)
    assert ok_a and not ok_b and why_b.startswith("coqc:")
