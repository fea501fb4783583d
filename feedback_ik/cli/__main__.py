"""``python -m feedback_ik.cli``: the ``feedback-ik`` command."""

from feedback_ik.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
