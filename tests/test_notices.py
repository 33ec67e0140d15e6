"""MuJoCo's empty-prefix notice, silenced around the project's own calls (model/notices.py), and only it."""

from __future__ import annotations

import warnings

import mujoco
import pytest

from hillmt_mj.model import notices, pulley

NOTICE = notices.EMPTY_PREFIX


def test_the_handler_drops_only_the_notice_and_comes_back_after():
    seen: list[str] = []
    before = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(seen.append)
    try:
        with notices.empty_prefix_quiet():
            with notices.empty_prefix_quiet():  # nested: the outer block still holds it after
                pass
            handler = mujoco.get_mju_user_warning()
            handler(NOTICE + " may prevent the model from being saved correctly.")
            handler("Nan, Inf or huge value in QACC at DOF 0.")
            with pytest.warns(UserWarning, match="other"):
                warnings.warn("other", UserWarning, stacklevel=1)
            warnings.warn(NOTICE + " (Python's form)", UserWarning, stacklevel=1)  # filtered: no error
        assert seen == ["Nan, Inf or huge value in QACC at DOF 0."]
        mujoco.get_mju_user_warning()("after")
        assert seen[-1] == "after"
    finally:
        mujoco.set_mju_user_warning(before)


def test_the_paper_model_builds_without_the_notice(capfd):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        pulley.build_model()
    out, err = capfd.readouterr()
    assert NOTICE not in out + err


def test_hillmt_myo_s_loading_prints_no_notice(capfd):
    """What `hillmt myo` loads first (myoLeg cut to its ankle, compiled) prints nothing; bare, it does."""
    myo_sim = pytest.importorskip("myo_sim")
    from hillmt_mj.studies.myo import ankle

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ankle.measure()
    out, err = capfd.readouterr()
    assert NOTICE not in out + err
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Python's form aside, MuJoCo prints it itself
        myo_sim.load_spec("myolegs")
    out, err = capfd.readouterr()
    assert NOTICE in out + err
