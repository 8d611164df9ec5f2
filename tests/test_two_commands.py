"""The test command is one command: the README's second bash block, the documentation's front page and
`.ci/run` run the same line, so what CI passes is what a user copies."""

import re

from conftest import ROOT


def _bash_blocks(path):
    return re.findall(r"```bash\n(.*?)\n```", (ROOT / path).read_text(encoding="utf-8"), re.S)


def test_the_readme_the_front_page_and_ci_run_the_same_test_command():
    readme = _bash_blocks("README.md")[1].strip()
    front = _bash_blocks("docs/index.md")[1].strip()
    ci = [line for line in (ROOT / ".ci/run").read_text(encoding="utf-8").splitlines()
          if "pytest" in line and not line.startswith("#")]
    print(f"README: {readme!r}\nfront page: {front!r}\n.ci/run: {ci!r}")
    assert "python -m pytest" in readme
    assert front == readme, "docs/index.md's test command differs from the README's"
    assert ci == [readme], ".ci/run does not run the README's test command"
