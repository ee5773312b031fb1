"""``python -m rfel_pin``: the ``rfel-pin`` command."""

from .cli import main

if __name__ == "__main__":
    raise SystemExit(main())
