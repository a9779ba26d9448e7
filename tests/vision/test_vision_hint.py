"""wbrd_vision.hint.ReferenceHint: the controller's reference moved on to a frame's time (the
camera node and the in-process runner share it)."""

import numpy as np

from wbrd_vision.hint import ReferenceHint


def test_reference_is_moved_on_by_its_rate_and_ages_out():
    h = ReferenceHint(max_age=0.25)
    assert not h.known and h.at(1.0) is None
    h.update(1.0, np.arange(5.0), [1.0, -2.0, np.nan, 0.0, 4.0])  # a NaN rate counts as 0
    assert h.known
    np.testing.assert_allclose(h.at(1.05), [0.05, 0.9, 2.0, 3.0, 4.2])
    assert h.at(1.0) is None  # the frame the reference answered, or an earlier one: no hint
    assert h.at(0.9) is None
    assert h.at(1.3) is None  # older than max_age
    h.update(0.5, np.zeros(5), np.zeros(5))  # out of order: ignored
    np.testing.assert_allclose(h.at(1.05)[0], 0.05)
    h.update(1.05, np.ones(5), np.zeros(5))
    np.testing.assert_allclose(h.at(1.1), np.ones(5))
