"""README's code blocks are run, not just shown: every ```python block is executed (from the
repository root, after packaging) and must print what its comment says; the demo's
printed table in README must be what `prc-fmu` prints."""
import re
import subprocess
import sys

from conftest import ROOT

README = (ROOT / "README.md").read_text()


def blocks(lang):
    return re.findall(rf"```{lang}\n(.*?)```", README, flags=re.S)


def test_every_python_block_runs_and_prints_what_it_claims():
    py = blocks("python")
    assert py, "README has no python block"
    for code in py:
        p = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                           timeout=300)
        assert p.returncode == 0, f"{code}\n{p.stderr}"
        if "settles at G(0)" in code:
            # The five lines: the plant settles at G(0)·[0.1, 0] = [0.1, 0] (G11(0) = 1,
            # G21(0) = 0, models/arm.toml).
            y1, y2 = map(float, p.stdout.strip().splitlines()[-1].split())
            assert abs(y1 - 0.1) < 1e-3 and abs(y2) < 1e-3, p.stdout


def test_the_demo_table_in_readme_is_what_the_demo_prints(tmp_path):
    text = [b for b in blocks("") if "last period" in b]
    assert text, "README shows no demo output"
    p = subprocess.run([str(ROOT / "target" / "release" / "prc-fmu"), "run", "--out", tmp_path / "demo"],
                       cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    for line in text[0].splitlines():
        if line.startswith("joint"):
            assert line.split() == next(l.split() for l in p.stdout.splitlines()
                                        if l.startswith(line.split()[0] + " " + line.split()[1])), line
