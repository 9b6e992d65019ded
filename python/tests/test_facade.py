"""imunav.InsFilterMARG (the MATLAB insfilterMARG facade) from Python: defaults, property and
state round trips, Kalman updates with known answers, and argument errors."""
import copy
import os
import subprocess

import numpy as np
import pytest

import imunav


def test_version_is_the_cli_version():
    assert imunav.__version__ and imunav.__version__[0].isdigit()
    out = subprocess.run([os.environ["IMUNAV_CLI"], "--version"], capture_output=True, text=True, check=True)
    assert out.stdout == f"imunav {imunav.__version__}\n"


def test_defaults_are_matlabs():
    f = imunav.InsFilterMARG()
    assert f.ReferenceFrame == "NED" and f.IMUSampleRate == 100.0
    x = f.State
    assert x.shape == (22,)
    np.testing.assert_array_equal(x[:4], [1, 0, 0, 0])
    np.testing.assert_allclose(x[16:19], [27.5550, -2.4169, -16.0849])
    P = f.StateCovariance
    assert P.shape == (22, 22)
    np.testing.assert_allclose(np.diag(P)[4:], 1e-9, rtol=1e-12)
    np.testing.assert_array_equal(f.GyroscopeNoise, [1e-9] * 3)
    np.testing.assert_array_equal(f.MagnetometerBiasNoise, [0.1] * 3)


def test_stateinfo_is_one_based_and_covers_22_states():
    info = imunav.InsFilterMARG.stateinfo()
    assert list(info) == ["Orientation", "Position", "Velocity", "DeltaAngleBias", "DeltaVelocityBias",
                          "GeomagneticFieldVector", "MagnetometerBias"]
    np.testing.assert_array_equal(info["Orientation"], [1, 2, 3, 4])
    np.testing.assert_array_equal(info["Position"], [5, 6, 7])
    assert sorted(np.concatenate(list(info.values()))) == list(range(1, 23))


def test_state_and_covariance_round_trip():
    rng = np.random.default_rng(7)
    f = imunav.InsFilterMARG("ENU")
    x = rng.normal(size=22)
    x[:4] /= np.linalg.norm(x[:4])
    f.State = x
    np.testing.assert_allclose(f.State, x, rtol=0, atol=1e-15)
    P = f.StateCovariance * 3.0  # a valid 22x22 layout covariance, scaled
    f.StateCovariance = P
    np.testing.assert_allclose(f.StateCovariance, P, rtol=1e-12, atol=1e-24)
    f.State = np.concatenate([[2.0, 0, 0, 0], x[4:]])  # the quaternion is normalised
    np.testing.assert_allclose(f.State[:4], [1, 0, 0, 0])


def test_noise_properties_take_scalars_or_three_values():
    f = imunav.InsFilterMARG()
    f.GyroscopeNoise = 2e-8
    np.testing.assert_array_equal(f.GyroscopeNoise, [2e-8] * 3)
    f.AccelerometerNoise = [1.0, 2.0, 3.0]
    np.testing.assert_array_equal(f.AccelerometerNoise, [1, 2, 3])
    f.ReferenceLocation = np.array([50.0, 14.0, 300.0])
    np.testing.assert_array_equal(f.ReferenceLocation, [50, 14, 300])
    with pytest.raises(ValueError, match="AccelerometerBiasNoise"):
        f.AccelerometerBiasNoise = [1.0, 2.0]


def test_correct_with_equal_prior_and_measurement_variance_halves_the_difference():
    f = imunav.InsFilterMARG()
    z = np.array([1.0, -2.0, 0.5])
    r = f.correct([5, 6, 7], z, 1e-9)  # prior variance 1e-9 (default) = R: gain 1/2
    res, resCov = r
    assert r.accepted
    np.testing.assert_allclose(res, z)
    np.testing.assert_allclose(resCov, 2e-9 * np.eye(3), rtol=1e-12)
    np.testing.assert_allclose(f.State[4:7], z / 2, rtol=1e-12)
    np.testing.assert_allclose(np.diag(f.StateCovariance)[4:7], 0.5e-9, rtol=1e-9)


def test_residualgps_leaves_the_state_and_fusegps_moves_it():
    f = imunav.InsFilterMARG()
    f.ReferenceLocation = [45.0, 10.0, 100.0]
    lla = [45.0 + 1e-5, 10.0, 100.0]  # about 1.11 m north
    x0 = f.State
    res, S = f.residualgps(lla, 1.0)
    np.testing.assert_array_equal(f.State, x0)
    assert res.shape == (3,) and 1.10 < res[0] < 1.12 and abs(res[1]) < 1e-6 and abs(res[2]) < 1e-6
    np.testing.assert_allclose(S, (1.0 + 1e-9) * np.eye(3), rtol=1e-12)
    res6, S6 = f.fusegps(lla, 1.0, [0.5, 0.0, 0.0], 0.01)
    assert res6.shape == (6,) and S6.shape == (6, 6)
    np.testing.assert_allclose(res6[:3], res)
    assert 0 < f.State[4] < 1e-6  # tiny prior variance: the state barely moves, but towards the fix
    with pytest.raises(ValueError, match="velCov"):
        f.fusegps(lla, 1.0, [0.5, 0.0, 0.0])


def test_free_fall_integrates_gravity():
    f = imunav.InsFilterMARG()
    for _ in range(100):  # 1 s of zero specific force at 100 Hz
        f.predict([0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
    pos, q, vel = f.pose()
    assert 9.77 < vel[2] < 9.79  # WGS84 normal gravity at the equator: 9.7803 m/s^2
    assert abs(pos[2] - vel[2] / 2) < 0.06
    np.testing.assert_allclose(q, [1, 0, 0, 0], atol=1e-12)


def test_fusemag_and_residualmag_agree_before_the_update():
    f = imunav.InsFilterMARG()
    m = [20.0, 1.0, -40.0]
    r1, S1 = f.residualmag(m, 0.5)
    r2, S2 = f.fusemag(m, [0.5, 0.5, 0.5])
    np.testing.assert_allclose(r1, r2)
    np.testing.assert_allclose(S1, S2)


def test_copies_are_independent():
    f = imunav.InsFilterMARG()
    g = copy.deepcopy(f)
    f.correct([5], [1.0], 1e-9)
    assert g.State[4] == 0.0 and f.State[4] != 0.0


def test_bad_arguments_raise_value_errors():
    with pytest.raises(ValueError):
        imunav.InsFilterMARG("XYZ")
    f = imunav.InsFilterMARG()
    with pytest.raises(ValueError, match="1-based"):
        f.correct([0], [1.0], 1.0)
    with pytest.raises(ValueError, match="z has 1 values for 2 indices"):
        f.correct([5, 6], [1.0], 1.0)
    with pytest.raises(ValueError):
        f.predict([0.0, np.nan, 0.0], [0.0, 0.0, 0.0])
