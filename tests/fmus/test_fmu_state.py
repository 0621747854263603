"""FMU state: get, set and serialise, in every FMU of both FMI versions (docs/design.md, "FMU
framework: FMU state image"). Replays are exact contracts (the same C code on the same inputs), so outputs are
compared for equality; the refusals check the status, the log message and that the instance
kept its state."""
from __future__ import annotations

import ctypes
import json
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, instantiate_fmu, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException

from conftest import FMI_VERSIONS, MODELS, ROOT, fmu_path
from fuzz_fmi import fnv1a
from cosim.engine.fmus import Fmu, FmuError

CONTROLLERS = [m for m in MODELS if m != "DubinsPlant"]
H = 0.01
PLANT = dict(disturbance="random", d1_bar=0.1, d2_bar=0.1, seed=7, x0=0.3, y0=-0.4, theta0=0.2)
POSE, COMMANDS = ("x", "y", "theta"), ("omega", "v_cmd")
#: Enough steps for the projection's committed segment to move along the paper path.
K, N = 150, 250


class Loop:
    """A controller and the plant closed through their pose and command variables."""

    def __init__(self, root: Path, controller: str, version: int):
        self.ctrl = Fmu(fmu_path(root, controller, version))
        self.plant = Fmu(fmu_path(root, "DubinsPlant", version))
        self.plant.set(**PLANT)
        for f in (self.ctrl, self.plant):
            f.setup(0.0)
            f.exit_init()
        self.k = 0

    def step(self) -> tuple:
        pose = self.plant.get(POSE)
        self.ctrl.set(**pose)
        cmd = self.ctrl.get(COMMANDS)
        self.plant.set(omega=cmd["omega"], v=cmd["v_cmd"])
        row = tuple(self.ctrl.get(self.ctrl.output_names).values()) + tuple(
            self.plant.get(self.plant.output_names).values())
        for f in (self.ctrl, self.plant):
            f.do_step(self.k * H, H)
        self.k += 1
        return row

    def run(self, n: int) -> list[tuple]:
        return [self.step() for _ in range(n)]

    def states(self) -> list[bytes]:
        out = []
        for f in (self.ctrl, self.plant):
            s = f._slave.getFMUState()
            out.append(bytes(f._slave.serializeFMUState(s)))
            f._slave.freeFMUState(s)
        return out

    def restore(self, images: list[bytes], k: int) -> None:
        for f, image in zip((self.ctrl, self.plant), images):
            s = f._slave.deserializeFMUState(image)
            f._slave.setFMUState(s)
            f._slave.freeFMUState(s)
        self.k = k

    def close(self):
        self.ctrl.close()
        self.plant.close()


@pytest.mark.parametrize("version", FMI_VERSIONS)
@pytest.mark.parametrize("controller", CONTROLLERS)
def test_modelDescription_declares_state_support(fmu_dir, controller, version):
    for model in (controller, "DubinsPlant"):
        md = read_model_description(str(fmu_path(fmu_dir, model, version)))
        for interface in filter(None, (md.coSimulation, md.modelExchange)):
            assert interface.canGetAndSetFMUstate and interface.canSerializeFMUstate


@pytest.mark.parametrize("version", FMI_VERSIONS)
@pytest.mark.parametrize("controller", CONTROLLERS)
def test_restored_state_replays_the_same_steps(fmu_dir, controller, version):
    """Get the state of both FMUs, step N, set it back, step N again: the same outputs, bit for
    bit, through the projection's committed segment and the disturbance profile."""
    loop = Loop(fmu_dir, controller, version)
    try:
        loop.run(K)
        images = loop.states()
        first = loop.run(N)
        loop.restore(images, K)
        second = loop.run(N)
        assert first == second
        assert len(set(first)) == N  # the loop moved: the replay is not trivially constant
    finally:
        loop.close()


#: Continues a loop from serialised images in a fresh process and prints its rows (JSON of
#: float.hex, exact).
CHILD = """
import json, sys
sys.path[:0] = {paths!r}
from pathlib import Path
from test_fmu_state import Loop
jobs = json.loads(sys.stdin.read())
out = []
for root, controller, version, images, k, n in jobs:
    loop = Loop(Path(root), controller, version)
    loop.restore([bytes.fromhex(i) for i in images], k)
    out.append([[float(v).hex() for v in row] for row in loop.run(n)])
    loop.close()
print(json.dumps(out))
"""


def test_serialised_state_continues_in_a_fresh_process(fmu_dir):
    """Serialise in this process, deserialise in another: the continuation equals the
    uninterrupted run bit for bit (every controller with the plant, both FMI versions)."""
    jobs, expected = [], []
    for version in FMI_VERSIONS:
        for controller in CONTROLLERS:
            loop = Loop(fmu_dir, controller, version)
            loop.run(K)
            images = loop.states()
            expected.append([[float(v).hex() for v in row] for row in loop.run(N)])
            loop.close()
            jobs.append([str(fmu_dir), controller, version, [i.hex() for i in images], K, N])
    code = CHILD.format(paths=[str(Path(__file__).parent), str(ROOT / "tests"), str(ROOT)])
    proc = subprocess.run([sys.executable, "-c", code], input=json.dumps(jobs),
                          capture_output=True, text=True, check=True)
    assert json.loads(proc.stdout) == expected


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_fmpy_resumes_from_a_serialised_state(fmu_dir, version):
    """fmpy's simulate_fmu(fmu_state=...) resumed halfway equals the uninterrupted run."""
    path = str(fmu_path(fmu_dir, "DubinsPlant", version))
    start = dict(PLANT, omega=0.6, v=0.9, disturbance="telegraph")
    # fmpy computes the communication points as start_time + n h, so the resumed run passes
    # the times of the uninterrupted one exactly only on a binary grid: h = 2**-7 s.
    kw = dict(output_interval=2.0**-7, output=list(POSE + ("d1", "d2")))
    full = simulate_fmu(path, stop_time=2.0, start_values=start, **kw)
    md = read_model_description(path)
    fmu = instantiate_fmu(extract(path), md, "CoSimulation")
    simulate_fmu(path, stop_time=1.0, start_values=start, fmu_instance=fmu, terminate=False,
                 model_description=md, **kw)
    state = fmu.getFMUState()
    image = bytes(fmu.serializeFMUState(state))
    fmu.freeFMUState(state)
    fmu.terminate()
    fmu.freeInstance()
    rest = simulate_fmu(path, start_time=1.0, stop_time=2.0, fmu_state=image, **kw)
    half = np.searchsorted(full["time"], 1.0)
    assert len(rest) == len(full) - half
    for name in kw["output"]:
        np.testing.assert_array_equal(rest[name], full[name][half:])


# ---- refusals ---------------------------------------------------------------------------------

def _reseal(body: bytes) -> bytes:
    """An image with the checksum recomputed: past the frame check, to the value checks."""
    return body + struct.pack("<Q", fnv1a(body))


def _payload_offset(image: bytes) -> int:
    (token_n,) = struct.unpack_from("<I", image, 8)
    return 12 + token_n + 8


def _bad_images(image: bytes, other: bytes) -> dict[str, tuple[bytes, str]]:
    """Name -> (image, what the log message says)."""
    body = image[:-8]
    p = _payload_offset(image)
    time_bad = bytearray(body)
    time_bad[p + 4:p + 12] = struct.pack("<d", float("nan"))
    mode_bad = bytearray(body)
    mode_bad[p:p + 4] = struct.pack("<I", 99)
    flipped = bytearray(image)
    flipped[len(image) // 2] ^= 0x10
    return {
        "empty": (b"", "no FMU state image"),
        "truncated": (image[:-1], "not the length its header gives"),
        "extended": (image + b"\0", "not the length its header gives"),
        "flipped bit": (bytes(flipped), "checksum"),
        "magic": (b"XXXX" + image[4:], "wrong magic number"),
        "format": (_reseal(body[:4] + struct.pack("<I", 77) + body[8:]), "format version 77"),
        "another model": (other, "another model or build"),
        "NaN time": (_reseal(bytes(time_bad)), "invalid time"),
        "mode": (_reseal(bytes(mode_bad)), "invalid interface state"),
        "short payload": (_reseal(body[:p - 8] + struct.pack("<Q", len(body) - p - 1)
                                  + body[p:-1]), "ends early"),
    }


def _image(f: Fmu) -> bytes:
    s = f._slave.getFMUState()
    out = bytes(f._slave.serializeFMUState(s))
    f._slave.freeFMUState(s)
    return out


@pytest.mark.parametrize("version", FMI_VERSIONS)
@pytest.mark.parametrize("model", MODELS)
def test_bad_images_are_refused_with_a_message_and_change_nothing(fmu_dir, model, version):
    other_model = "IsmController" if model == "DubinsPlant" else "DubinsPlant"
    with Fmu(fmu_path(fmu_dir, model, version)) as f, \
            Fmu(fmu_path(fmu_dir, other_model, version)) as other:
        for g in (f, other):
            g.setup(0.0)
            g.exit_init()
        for k in range(20):
            f.do_step(k * H, H)
        before = f.get(f.output_names)  # outputs computed, so that the image holds them
        image = _image(f)
        for name, (bad, says) in _bad_images(image, _image(other)).items():
            n_log = len(f.log)
            with pytest.raises(FMICallException):
                s = f._slave.deserializeFMUState(bad)
                try:
                    f._slave.setFMUState(s)
                finally:
                    f._slave.freeFMUState(s)
            assert says in f.log[-1].message, (name, [m.message for m in f.log[n_log:]])
            assert _image(f) == image, name
        assert f.get(f.output_names) == before
        f.do_step(20 * H, H)  # the instance still works


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_state_is_refused_in_the_error_state(fmu_dir, version):
    with Fmu(fmu_path(fmu_dir, "DubinsPlant", version)) as f:
        f.setup(0.0)
        f.exit_init()
        with pytest.raises(FmuError):
            f.do_step(0.0, 1000.0)  # beyond the RK4 steps of one doStep: the Error state
        for call in (f._slave.getFMUState, lambda: f._slave.setFMUState(None)):
            n_log = len(f.log)
            with pytest.raises(FMICallException):
                call()
            assert "must not be called in Error" in f.log[n_log].message


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_a_co_simulation_state_is_refused_by_a_model_exchange_instance(fmu_dir, version):
    from test_model_exchange import _model

    with Fmu(fmu_path(fmu_dir, "DubinsPlant", version)) as f:
        f.setup(0.0)
        f.exit_init()
        image = _image(f)
    messages: list[str] = []
    model = _model(fmu_dir, version, messages)  # (fmpy's FMI 2 logger proxy is global: after f)
    try:
        with pytest.raises(FMICallException):
            model.setFMUState(model.deserializeFMUState(image))
        assert "state of a co-simulation instance, this one is Model Exchange" in messages[-1]
    finally:
        model.freeInstance()


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_model_exchange_state_restores_the_latched_disturbance(fmu_dir, version):
    """Model Exchange: the telegraph latch (a discrete state), the time, the continuous states
    and Continuous-Time Mode come back with the state."""
    from test_model_exchange import _model

    messages: list[str] = []
    model = _model(fmu_dir, version, messages, start={"disturbance": "telegraph", "v": 0.9,
                                                      "omega": 0.6})
    update = model.newDiscreteStates if version == 2 else model.updateDiscreteStates

    def derivatives():
        dx = (ctypes.c_double * 4)()
        (model.getDerivatives if version == 2 else model.getContinuousStateDerivatives)(dx, 4)
        return list(dx)

    try:
        update()
        model.enterContinuousTimeMode()
        model.setTime(0.37)
        model.setContinuousStates((ctypes.c_double * 4)(0.5, -0.2, 1.1, 0.0), 4)
        expected = derivatives()
        state = model.getFMUState()
        changed = False
        for t in np.arange(0.5, 5.0, 0.25):  # a later latch with other values
            model.enterEventMode()
            model.setTime(float(t))
            update()
            model.enterContinuousTimeMode()
            if derivatives() != expected:
                changed = True
                break
        assert changed
        model.enterEventMode()
        model.setFMUState(state)  # back to Continuous-Time Mode with the first latch
        model.freeFMUState(state)
        assert derivatives() == expected
        model.setContinuousStates((ctypes.c_double * 4)(0.5, -0.2, 1.1, 0.0), 4)  # allowed again
    finally:
        model.freeInstance()


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_restored_state_replays_the_lag_and_the_delay_line(fmu_dir, version):
    """The lag's state (the output omega_lag) and the delay line's held commands are in the
    image: restored halfway, in the same or a fresh instance, the plant under a lag of 30 ms
    and a delay of 2.5 steps replays the same outputs bit for bit; a restored line that no
    plant could have built (an entry count beyond its length, times out of order, a stray
    command in an unused slot) is refused."""
    params = dict(PLANT, tau_omega=0.03, delay_omega=0.025)
    commands = np.random.default_rng(2).uniform(-1.5, 1.5, 2 * N)

    def run(f, ks):
        rows = []
        for k in ks:
            f.set(omega=float(commands[k]), v=0.8)
            rows.append(tuple(f.get(f.output_names).values()))
            f.do_step(k * H, H)
        return rows

    path = fmu_path(fmu_dir, "DubinsPlant", version)
    with Fmu(path) as f, Fmu(path) as fresh:
        for g in (f, fresh):
            g.set(**params)
            g.setup(0.0)
            g.exit_init()
        run(f, range(K))
        image = _image(f)
        first = run(f, range(K, 2 * N))
        s = f._slave.deserializeFMUState(image)
        f._slave.setFMUState(s)
        fresh._slave.setFMUState(s)
        f._slave.freeFMUState(s)
        assert run(f, range(K, 2 * N)) == first
        assert run(fresh, range(K, 2 * N)) == first
        assert len({row[-1] for row in first}) > 1  # outputs moved
        body = image[:-8]
        # after the line: the slew limiter's held command and the sensor's three lines (head,
        # count, times, samples) and its counter (model.h, MODEL_STATE_IMAGE)
        after_line = 8 + 3 * (2 * 8 + 2 * 8 * 1024) + 8
        # the count, then the line's times and commands
        count_at = len(body) - after_line - 2 * 8 * 1024 - 8
        (count,) = struct.unpack_from("<d", body, count_at)
        assert 2.0 <= count <= 5.0  # the command in force and those still to come
        too_many = bytearray(body)
        too_many[count_at:count_at + 8] = struct.pack("<d", 1025.0)
        (head,) = struct.unpack_from("<d", body, count_at - 8)
        unordered = bytearray(body)  # the oldest entry's time after the newest's
        t_at = count_at + 8 + 8 * int(head)
        unordered[t_at:t_at + 8] = struct.pack("<d", 1e3)
        stray = bytearray(body)  # a command in an unused slot
        u_at = count_at + 8 + 8 * 1024 + 8 * ((int(head) + int(count)) % 1024)
        stray[u_at:u_at + 8] = struct.pack("<d", 0.5)
        for bad in (too_many, unordered, stray):
            with pytest.raises(FMICallException):
                s = f._slave.deserializeFMUState(_reseal(bytes(bad)))
                try:
                    f._slave.setFMUState(s)
                finally:
                    f._slave.freeFMUState(s)
            assert "invalid omega_line; the state was not set" in f.log[-1].message
