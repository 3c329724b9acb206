"""tools/testing/mutants.py: the pattern location and the outcome parsing (the tool itself is not run)."""
import ast
import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools"))

import mutants  # noqa: E402


def _tree(tmp_path, files):
    for rel, text in files.items():
        path = tmp_path / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return str(tmp_path)


def test_unique_text_is_found_wherever_it_moved(tmp_path):
    root = _tree(tmp_path, {"taichi_sph/a.py": "x = 1\n", "scenes/b.py": "y = c0 * c0\n",
                            "tools/c.py": "y = c0 * c0\n"})  # tools/ is not searched
    m = mutants.Mutation("eos", "c0 * c0", "c0")
    assert mutants.locate(m, root) == (os.path.join("scenes", "b.py"), 4)
    path, original = mutants.apply(m, root)
    assert open(path).read() == "y = c0\n" and original == "y = c0 * c0\n"


@pytest.mark.parametrize("files, why", [
    ({"taichi_sph/a.py": "x = 1\n"}, "not found"),
    ({"taichi_sph/a.py": "p = c0 * c0\n", "taichi_sph/sub/b.py": "q = c0 * c0\n"}, "occurs 2 times"),
    ({"taichi_sph/a.py": "p = c0 * c0 * c0 * c0\n"}, "occurs 3 times"),  # overlapping, in one file
])
def test_missing_or_ambiguous_text_is_an_error(tmp_path, files, why):
    root = _tree(tmp_path, files)
    with pytest.raises(mutants.PatternError, match=why):
        mutants.locate(mutants.Mutation("eos", "c0 * c0", "c0"), root)


def test_every_mutation_applies_once_and_still_parses():
    names = [m.name for m in mutants.MUTATIONS]
    assert len(names) == len(set(names)) >= 20
    for m in mutants.MUTATIONS:
        assert m.old != m.new, m.name
        rel, k = mutants.locate(m, ROOT)
        text = open(os.path.join(ROOT, rel)).read()
        ast.parse(text[:k] + m.new + text[k + len(m.old):])


def test_first_failure_is_read_from_the_short_summary():
    out = ("....F\n=== short test summary info ===\n"
           "FAILED tests/test_riemann.py::test_beta_zhang_values - assert 1 == 2\n"
           "FAILED tests/test_kernel.py::test_value_at_origin - x\n1 failed, 4 passed\n")
    assert mutants.first_failure(out) == "tests/test_riemann.py::test_beta_zhang_values"
    assert mutants.first_failure("ERROR tests/test_a.py::test_b - fixture\n") == "tests/test_a.py::test_b"
    assert mutants.first_failure("5 passed\n") is None
