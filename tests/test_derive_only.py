"""python -m derive --model FILE --out DIR --only rg|barrier|surface: one part regenerated, the folder stays one
derivation (issue 22)."""

import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
Q8 = ROOT / "tests" / "data" / "models"


def _derive(*args):
    return subprocess.run([sys.executable, "-m", "derive", *args], cwd=ROOT, capture_output=True, text=True)


def test_only_one_part_reproduces_the_full_folder(tmp_path):
    out = tmp_path / "q8"
    shutil.copytree(Q8 / "q8", out, ignore=shutil.ignore_patterns("__pycache__"))
    before = {p.name: p.read_bytes() for p in out.glob("*.py")}
    (out / "pogorelov.py").unlink()  # the part to regenerate
    r = _derive("--model", str(Q8 / "q8.py"), "--out", str(out), "--only", "barrier", "-q")
    assert r.returncode == 0, r.stderr
    assert {p.name: p.read_bytes() for p in out.glob("*.py")} == before  # byte for byte the full derivation's
    assert _derive("--model", str(Q8 / "q8.py"), "--out", str(out), "--check", "-q").returncode == 0


def test_only_needs_a_model_folder(tmp_path):
    r = _derive("--only", "barrier")
    assert r.returncode == 2 and "--only barrier" in r.stderr
    r = _derive("--model", str(Q8 / "q8.py"), "--out", str(tmp_path / "empty"), "--only", "rg")
    assert r.returncode == 2 and "no contract.py" in r.stderr
