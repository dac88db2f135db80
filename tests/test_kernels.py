"""The compiled-kernel helpers: the kernel cache's invalidation, the small-angle arctangent and the
compiled standard normal draws."""

import numpy as np
import pytest

from vvlp_sumo.angles import atan2_near_zero
from vvlp_sumo.jit import STAMP_NAME, refresh_kernel_cache
from vvlp_sumo.normals import MIN_COMPILED_VALUES, standard_normals


def test_kernel_cache_is_dropped_when_any_source_changes(tmp_path):
    """numba re-checks only a kernel's own file: a helper inlined from another module must drop
    the cache too. Unchanged sources keep it; a change anywhere drops every cached kernel."""
    (tmp_path / "a.py").write_text("x = 1\n")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "b.py").write_text("y = 2\n")
    cached = [
        tmp_path / "sub" / "__pycache__" / "b.kern-3.py311.nbi",
        tmp_path / "sub" / "__pycache__" / "b.kern-3.py311.1.nbc",
    ]
    cached[0].parent.mkdir()

    def fill():
        for f in cached:
            f.write_bytes(b"compiled")

    fill()
    assert refresh_kernel_cache(tmp_path)  # no digest recorded yet
    assert not any(f.exists() for f in cached) and (tmp_path / "__pycache__" / STAMP_NAME).exists()
    fill()
    assert not refresh_kernel_cache(tmp_path)  # same sources: kept
    assert all(f.exists() for f in cached)
    (tmp_path / "a.py").write_text("x = 3\n")  # another module than the kernel's
    assert refresh_kernel_cache(tmp_path)
    assert not any(f.exists() for f in cached)


def test_atan2_near_zero_equals_arctan2():
    """The series branch (|num| <= den / 8) and the arctan2 fallback both agree with numpy's
    arctan2 to round-off, across the branch boundary and in every quadrant."""
    rng = np.random.default_rng(3)
    den = rng.uniform(-2.0, 2.0, 4000)
    num = den * np.concatenate([rng.uniform(-0.2, 0.2, 2000), rng.uniform(-50, 50, 2000)])
    num[:8] = [0.125, -0.125, 0.1250001, 0.0, -0.0, 1.0, -1.0, 0.0]
    den[:8] = [1.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, -1.0]
    got = np.array([atan2_near_zero(a, b) for a, b in zip(num, den)])
    np.testing.assert_allclose(got, np.arctan2(num, den), rtol=4e-16, atol=1e-300)


@pytest.mark.parametrize("bit_generator", [np.random.PCG64, np.random.SFC64, np.random.MT19937, np.random.Philox])
def test_compiled_standard_normals_are_numpys_values_and_leave_the_same_state(bit_generator):
    """Every seeded result rests on the compiled draws being numpy's own: the same values in the
    same order for each shape (compiled above MIN_COMPILED_VALUES, numpy's call below it), and
    the generator left where numpy leaves it (the next draws, normal and uniform, agree). 2 000
    000 values pass the ziggurat's slower branches many times: its wedges (~1 % of the values)
    and its tail beyond 3.654 (2.6e-4 of them, ~500 values)."""
    shapes = [(2_000_000,), (MIN_COMPILED_VALUES - 1,), (0, 4), (31_000, 4), (7, 5, 2)]
    ours, numpys = np.random.Generator(bit_generator(11)), np.random.Generator(bit_generator(11))
    for shape in shapes:
        got, want = standard_normals(ours, shape), numpys.standard_normal(shape)
        assert got.shape == want.shape and got.dtype == want.dtype
        np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(ours.standard_normal(5), numpys.standard_normal(5))
    np.testing.assert_array_equal(ours.random(5), numpys.random(5))
