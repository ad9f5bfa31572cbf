"""The repository's scripts, a package so that the tests (and one script another) import them as
`scripts.serve`, `scripts.load_test`, ...; each still runs as `python3 scripts/NAME.py`."""
