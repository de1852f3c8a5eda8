"""zmpwalk's errors cross process boundaries as themselves."""

from __future__ import annotations

import multiprocessing
import pickle

import pytest

from zmpwalk.exceptions import InvalidParameter, UnstableDesign, ZmpwalkError
from zmpwalk.online.config import QpMpcConfig, RecoveryConfig
from zmpwalk.sweep.spec import SpecError, parse_spec


def _errors() -> list[ZmpwalkError]:
    """Real errors, each raised by the code that raises it for users."""
    out: list[ZmpwalkError] = []
    for make in (
        lambda: QpMpcConfig(horizon=1),
        lambda: parse_spec({"run": "stand", "vary": {"friction": {"uniform": [1.0, 0.5]}}}),
    ):
        with pytest.raises(ZmpwalkError) as err:
            make()
        out.append(err.value)
    out.append(SpecError("out", "a sweep command's field", spec_key=False))
    out.append(UnstableDesign("closed loop not stable", spectral_radius=1.02))
    return out


@pytest.mark.parametrize("err", _errors(), ids=lambda e: type(e).__name__)
def test_an_error_pickles_with_its_attributes(err: ZmpwalkError) -> None:
    back = pickle.loads(pickle.dumps(err))
    assert type(back) is type(err) and str(back) == str(err)
    assert back.__dict__ == err.__dict__


def _walker_in_a_worker(_: int) -> None:
    from zmpwalk.online.walker import OnlineWalker

    # single_support must be a whole number of MPC samples (0.1 s)
    OnlineWalker(QpMpcConfig(), recovery=RecoveryConfig(single_support=0.15))


def test_a_worker_processes_refusal_reaches_the_caller_as_itself() -> None:
    # the pool unpickles the worker's exception; one that cannot be unpickled stalls
    # the pool's result thread and map never returns
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(1) as pool:
        pending = pool.map_async(_walker_in_a_worker, [0])
        with pytest.raises(InvalidParameter) as err:
            pending.get(timeout=60)
    assert err.value.field == "recovery.single_support"
    assert "whole multiple of sampling_period" in err.value.message
