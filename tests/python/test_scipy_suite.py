"""scipy's own Rotation test file against rotkit (scipy_rotation_suite.py
rebinds its import at run time): every test passes but those listed as out
of scope, each with its reason."""

import scipy_rotation_suite as suite


def test_scipys_rotation_tests_pass_against_rotkit():
    passed, counted, failures = suite.run()
    assert failures == [], "\n".join(failures)
    assert counted - passed == len(suite.OUT_OF_SCOPE)
    assert passed >= suite.REQUIRED_PASS_FRACTION * counted
    assert counted >= 300  # the suite really ran (scipy 1.17.1 has 302)
