"""Example driver scripts of the Python API (``coupling.api``); each runs as
``python -m coupling.examples.NAME --help`` and is run by the tests."""
