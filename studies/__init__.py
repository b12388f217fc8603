"""Studies of legvs: the measurements behind the reports, written against its public API.

Each module is one study (or a helper several share) and runs from the source tree:
``python scripts/<name>.py`` is its command line. A study imports legvs only as a user
would, ``from legvs import ...`` (``tests/studies/test_public_api.py`` checks it), so
what a report measures is what the library offers.
"""
