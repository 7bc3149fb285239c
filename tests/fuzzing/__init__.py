"""Fuzzing of design files and of the command line (issue 10, "Tests and figures").

:mod:`tests.fuzzing.mutate` makes hostile inputs from the shipped presets,
:mod:`tests.fuzzing.cases` turns them into whole CLI invocations and
:mod:`tests.fuzzing.harness` runs one invocation in-process and classifies it. The
suite (``tests/cli/test_fuzz.py``) and the bigger campaign (``bench/fuzz_campaign.py``)
share all three; every generator takes a :class:`random.Random`, so hypothesis drives
them through ``st.randoms()`` and the campaign through a seeded ``Random``.
"""
