"""Print the README's test command: the one shell block after "Run the tests:".

`.ci/run` runs what this prints, so that CI and a new user run the same line;
`tests/test_docs.py` checks that the README holds exactly one such block of one line.
"""

import re
import sys
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_command(text: str) -> str:
    """The single line of the ```bash block that follows "Run the tests:"."""
    found = re.search(r"Run the tests:\s*```bash\n(.*?)\n```", text, flags=re.S)
    if found is None or "\n" in found.group(1).strip():
        raise SystemExit("README.md: no one-line ```bash block after 'Run the tests:'")
    return found.group(1).strip()


if __name__ == "__main__":
    sys.stdout.write(test_command(README.read_text(encoding="utf-8")) + "\n")
