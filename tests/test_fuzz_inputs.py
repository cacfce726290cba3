"""Property-based: whatever a user feeds the readers and the model builders, the outcome
is a result or a :class:`~horolab.errors.HorolabError`, never another exception.

Generated here: configuration dicts (as TOML would give them) and TOML text, ``--set``
strings, period and tick tables (CSV text, good and malformed), and audio files (short
WAVs of any content, and damaged ones). The model is built (config → clock, with its
cheap derived quantities and the run-size check), never simulated.
"""

from __future__ import annotations

import io
import math
import string
import tempfile
from pathlib import Path

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, example, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from horolab.config import (  # noqa: E402
    SECTIONS,
    apply_set,
    clock_from_config,
    load_config_file,
    load_preset,
    resolve_config,
)
from horolab.errors import HorolabError  # noqa: E402
from horolab.model.escapements import ESCAPEMENTS  # noqa: E402
from horolab.model.noise import NOISES, GasNoise  # noqa: E402

FUZZ = settings(
    max_examples=300,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
    derandomize=True,
)
FEW = settings(FUZZ, max_examples=100)

# ---- values as TOML (and --set) can give them ---------------------------------------
numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e-300, 5e-324, 1e300, -1.0, 0.5, 3.2, 1e-9, 1e9, 10.5]),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.sampled_from([0, 1, 2, 10, 20, 1000, 2**63, -1]),
)
scalars = st.one_of(
    numbers,
    st.booleans(),
    st.text(max_size=12),
    st.sampled_from(["white", "gas", "maxwell-boltzmann", "none", "paper", "run", "fit"]),
)
# mostly scalars; now and then an array or a table where a number belongs (cheap to draw)
values = st.one_of(
    scalars,
    st.lists(numbers, max_size=2),
    st.dictionaries(st.sampled_from(["a", "kind"]), numbers, max_size=1),
)


def _keys(section: str) -> list[str]:
    from dataclasses import fields

    from horolab.config import PLAIN_SECTIONS

    if section in PLAIN_SECTIONS:
        return [f.name for f in fields(PLAIN_SECTIONS[section])]
    registry = ESCAPEMENTS if section == "escapement" else NOISES
    return ["kind", *{f.name for cls in registry.values() for f in fields(cls)}]


@st.composite
def configs(draw) -> dict:
    cfg: dict = {}
    for section in draw(st.lists(st.sampled_from([*SECTIONS, "clock", "about"]), max_size=5)):
        keys = _keys(section) if section in SECTIONS else ["x"]
        entries = draw(
            st.dictionaries(st.sampled_from([*keys, "bogus"]), values, max_size=len(keys))
        )
        if section in ("escapement", "noise") and draw(st.booleans()):
            registry = ESCAPEMENTS if section == "escapement" else NOISES
            entries["kind"] = draw(st.sampled_from([*registry, "nope"]))
        cfg[section] = entries if draw(st.integers(0, 9)) else draw(values)
    return cfg


def _exercise(clock) -> None:
    """The cheap things a run asks of a clock first (no integration, no gas run)."""
    from horolab.simulate import check_run_size

    clock.predicted_amplitude_rad()
    clock.escapement.kernel_params()
    clock.escapement.energy_per_cycle_J(0.1)
    if not isinstance(clock.noise, GasNoise):
        clock.noise.kernel_noise(clock.integration.dt_s)
        clock.noise.std_torque_Nm(clock.integration.dt_s)
    check_run_size(clock, 1000)


def _result_or_user_error(fn, *args, **kwargs):
    try:
        return fn(*args, **kwargs)
    except HorolabError as exc:
        assert str(exc) and "\n" not in str(exc).strip(), repr(exc)
        return None


@FUZZ
@given(configs())
def test_any_configuration_builds_a_clock_or_a_user_error(cfg):
    clock = _result_or_user_error(clock_from_config, cfg)
    if clock is not None:
        _result_or_user_error(_exercise, clock)


@FUZZ
@given(
    st.sampled_from(["fig5", "lego"]),
    st.lists(
        st.one_of(
            st.text(max_size=30),
            st.builds(
                lambda s, k, v: f"{s}.{k}={v}",
                st.sampled_from([*SECTIONS, "nope", ""]),
                st.sampled_from(sorted({k for s in SECTIONS for k in _keys(s)} | {"x", ""})),
                st.one_of(
                    st.text(max_size=12),
                    numbers.map(repr),
                    st.sampled_from(["'gas'", "'white'", "nan", "inf", "1e999", "[1]", "{a=1}"]),
                ),
            ),
        ),
        max_size=4,
    ),
)
def test_any_set_strings_give_a_config_or_a_user_error(preset, sets):
    cfg = _result_or_user_error(resolve_config, preset, None, sets)
    if cfg is not None:
        _result_or_user_error(_exercise, clock_from_config(cfg))
    base = load_preset(preset)
    for s in sets:
        base = _result_or_user_error(apply_set, base, s) or base


toml_text = st.one_of(
    st.text(max_size=200),
    st.lists(
        st.sampled_from(
            [
                "[pendulum]",
                "[noise]",
                "[escapement]",
                "[integration]",
                "[environment]",
                "[[pendulum]]",
                "kind = 'gas'",
                "kind = 'chronometer'",
                "particles = 10.5",
                "restitution = 5",
                "length_m = 1e300",
                "quality_factor = -1",
                "dt_s = 1e-300",
                "transient_periods = 99999999999999999",
                "std_Nm = 'x'",
                "half_width_rad = 4",
                "x = [",
                'mass_kg = """',
                "a.b.c = 1",
            ]
        ),
        max_size=8,
    ).map("\n".join),
)


@FEW
@given(toml_text)
def test_any_toml_file_reads_or_gives_a_user_error(text):
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "c.toml"
        path.write_text(text, encoding="utf-8", errors="surrogatepass")
        cfg = _result_or_user_error(load_config_file, path)
        if cfg is not None:
            _result_or_user_error(clock_from_config, cfg)


# ---- period and tick tables ---------------------------------------------------------
cells = st.one_of(
    numbers.map(repr),
    st.sampled_from(["", "nan", "inf", "-inf", "1e-300", "1e200", "1.8", "abc", '"', "1,2"]),
    st.text(alphabet=string.printable, max_size=8),
)


@st.composite
def tables(draw) -> str:
    header = draw(
        st.sampled_from(
            ["period_s", "time_s,side", "start_s,period_s", "tick_s", "T_s", "", "a,b,c"]
        )
    )
    width = max(1, header.count(",") + 1)
    rows = draw(st.lists(st.lists(cells, min_size=1, max_size=width + 1), max_size=20))
    body = "\n".join(",".join(r) for r in rows)
    if draw(st.booleans()):  # a well-formed numeric body with a few bad cells
        n = draw(st.integers(0, 60))
        vals = 1.8 + 1e-3 * np.random.default_rng(n).standard_normal(n)
        body = "\n".join(f"{v!r}" if width == 1 else f"{v!r},1" for v in vals.tolist())
    return (header + "\n" if header else "") + body


def _write(d: str, name: str, text: str) -> Path:
    p = Path(d) / name
    p.write_text(text, encoding="utf-8", errors="surrogatepass")
    return p


@FUZZ
@given(tables(), st.sampled_from(["auto", "periods", "ticks"]), st.integers(1, 3))
@example('",0.0\n0.0\n",0.0', "auto", 1)  # a quoted header holding a newline (found once)
@example("period_s\n9223372036854775808", "auto", 1)  # beyond int64 (found once)
def test_any_period_file_loads_or_gives_a_user_error(text, kind, k):
    from horolab.analysis.loading import load_period_record

    with tempfile.TemporaryDirectory() as d:
        path = _write(d, "p.csv", text)
        _result_or_user_error(load_period_record, path, input=kind, ticks_per_period=k)


@FEW
@given(tables())
def test_any_period_file_is_analysed_or_gives_a_user_error(text):
    """The whole ``analyze`` command in-process (its exit status 2 is a HorolabError)."""
    import contextlib

    from horolab.cli import main

    with tempfile.TemporaryDirectory() as d:
        path = _write(d, "p.csv", text)
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            assert main(["analyze", str(path), "--surrogates", "0", "--json"]) in (0, 2)


@FUZZ
@given(tables(), st.one_of(st.none(), numbers.filter(lambda v: isinstance(v, float))))
def test_any_tick_file_plans_a_recording_or_gives_a_user_error(text, offset):
    """What ``synth-audio --ticks`` does before rendering: read, check, plan."""
    from horolab.audio.synth import SynthSettings, plan
    from horolab.io import numeric_column, read_table

    def load_and_plan(path):
        table = read_table(path)
        if "time_s" not in table or "side" not in table:
            raise HorolabError("no time_s and side columns")
        t = numeric_column(table, "time_s", path)
        side = numeric_column(table, "side", path)
        if offset is not None:
            from horolab.validate import number

            t = t + number("--time-offset", offset)
        return plan(t, side, SynthSettings(knock_rate_hz=0.1), seed=1)

    with tempfile.TemporaryDirectory() as d:
        _result_or_user_error(load_and_plan, _write(d, "t.csv", text))


# ---- audio files --------------------------------------------------------------------
@st.composite
def audio_files(draw) -> bytes:
    import soundfile as sf

    rate = draw(st.sampled_from([1000, 8000, 44100]))
    n = draw(st.integers(0, 4000))
    channels = draw(st.integers(1, 3))
    x = np.random.default_rng(n).standard_normal((n, channels)) * draw(
        st.sampled_from([0.0, 1e-6, 0.1, 10.0])
    )
    subtype = draw(st.sampled_from(["PCM_16", "FLOAT"]))
    if subtype == "FLOAT" and n and draw(st.booleans()):
        x[draw(st.integers(0, n - 1)), 0] = draw(st.sampled_from([math.nan, math.inf]))
    buf = io.BytesIO()
    sf.write(buf, x, rate, subtype=subtype, format="WAV")
    data = bytearray(buf.getvalue())
    cut = draw(st.one_of(st.none(), st.integers(0, len(data))))
    if cut is not None:  # truncated, or with garbage written over part of it
        if draw(st.booleans()):
            data = data[:cut]
        else:
            junk = draw(st.binary(min_size=1, max_size=16))
            data[cut : cut + len(junk)] = junk
    return bytes(data)


@FEW
@given(
    audio_files(),
    st.integers(-1, 3),
    st.one_of(st.none(), st.floats(-1, 10)),
    st.one_of(st.none(), st.floats(-1, 10)),
)
def test_any_audio_file_reads_or_gives_a_user_error(data, channel, start, duration):
    from horolab.audio.read import audio_info, read_frames, select_span

    def read(path):
        info = audio_info(path)
        span = select_span(info, channel, start, duration)
        return read_frames(span, span.start, span.stop)

    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "r.wav"
        path.write_bytes(data)
        _result_or_user_error(read, path)
