"""``python -m sim.error_budget``: print the default cell's error budget as markdown."""

from sim.error_budget import main

if __name__ == "__main__":
    raise SystemExit(main())
