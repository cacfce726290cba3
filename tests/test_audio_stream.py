"""``horolab listen -``: recordings on standard input, as WAV or raw PCM."""

from __future__ import annotations

import io
import struct

import numpy as np
import pytest
import soundfile as sf

from _stdin import feed
from horolab.audio.stream import StreamReport, iter_stream, read_wav_header
from horolab.cli import main
from horolab.errors import HorolabError
from horolab.io import read_table


@pytest.fixture(scope="module")
def watch(tmp_path_factory):
    d = tmp_path_factory.mktemp("stream")
    wav = d / "watch.wav"
    argv = ["synth-audio", str(wav), "--bph", "28800", "--duration", "15", "--seed", "8"]
    assert main([*argv, "--amplitude-deg", "270", "--lift-angle", "50"]) == 0
    return wav


def beats_of(capsys, argv) -> dict[str, np.ndarray]:
    out = argv[argv.index("--out") + 1]
    assert main(argv) == 0, capsys.readouterr().err
    return read_table(out)


def test_stream_gives_the_beats_of_the_file(monkeypatch, capsys, watch, tmp_path):
    base = ["listen", "--lift-angle", "50", "--out"]
    from_file = beats_of(capsys, [*base[:1], str(watch), *base[1:], str(tmp_path / "f.csv")])
    feed(monkeypatch, watch.read_bytes())
    from_stdin = beats_of(capsys, [*base[:1], "-", *base[1:], str(tmp_path / "s.csv")])
    assert "warning" not in capsys.readouterr().err
    assert set(from_file) == set(from_stdin)
    for k in from_file:
        np.testing.assert_array_equal(from_file[k], from_stdin[k], err_msg=k)
    # raw PCM: the samples without the header
    x, fs = sf.read(watch, dtype="int16")
    feed(monkeypatch, x.astype("<i2").tobytes())
    raw = beats_of(
        capsys,
        [
            "listen",
            "-",
            "--raw-rate",
            str(fs),
            "--raw-format",
            "s16le",
            "--lift-angle",
            "50",
            "--out",
            str(tmp_path / "r.csv"),
        ],
    )
    for k in from_file:
        np.testing.assert_array_equal(from_file[k], raw[k], err_msg=k)


def test_a_stream_cut_mid_sample_gives_what_arrived_with_a_warning(
    monkeypatch, capsys, watch, tmp_path
):
    data = watch.read_bytes()
    feed(monkeypatch, data[: 44 + 2 * 44100 * 8 + 1])  # 8 s and one byte
    assert main(["listen", "-", "--json"]) == 0
    cap = capsys.readouterr()
    assert "inside a sample frame" in cap.err and "header announced" in cap.err
    assert '"beats_found"' in cap.out


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (b"", "empty"),
        (b"this is not audio at all\n", "not a WAV stream"),
        (b"RIFF\x00\x00", "inside its WAV header"),
        (b"RIFF\x24\x00\x00\x00WAVEfmt \x10\x00\x00\x00\x01\x00", "inside its WAV header"),
    ],
)
def test_bad_streams_give_one_line_and_status_2(monkeypatch, capsys, data, message):
    feed(monkeypatch, data)
    rc = main(["listen", "-"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and message in err


def test_a_wav_header_with_no_samples_is_an_error(monkeypatch, capsys, tmp_path):
    sf.write(tmp_path / "e.wav", np.zeros(0), 44100)
    feed(monkeypatch, (tmp_path / "e.wav").read_bytes())
    rc = main(["listen", "-"])
    assert rc == 2 and "no samples" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["-", "--raw-rate", "44100"], "both"),
        (["-", "--raw-rate", "12.5", "--raw-format", "s16le"], "raw sample rate"),
        (["-", "--raw-rate", "44100", "--raw-format", "s16le", "--raw-channels", "0"], "channels"),
        (["x.wav", "--raw-rate", "44100", "--raw-format", "s16le"], "standard input"),
    ],
)
def test_bad_raw_options(monkeypatch, capsys, argv, message):
    feed(monkeypatch, b"\x00" * 1000)
    rc = main(["listen", *argv])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and message in err


@pytest.mark.parametrize("subtype", ["PCM_U8", "PCM_16", "PCM_24", "PCM_32", "FLOAT", "DOUBLE"])
def test_every_wav_encoding_decodes_to_the_samples_libsndfile_reads(tmp_path, subtype):
    rng = np.random.default_rng(1)
    x = np.clip(0.3 * rng.standard_normal((5000, 2)), -1, 1)
    path = tmp_path / "x.wav"
    sf.write(path, x, 48000, subtype=subtype)
    stream = io.BytesIO(path.read_bytes())
    fmt = read_wav_header(stream)
    assert (fmt.sample_rate_hz, fmt.channels) == (48000, 2)
    report = StreamReport(fmt)
    got = np.concatenate(list(iter_stream(stream, fmt, report, chunk_bytes=999)))
    assert report.frames == 5000 and not report.warnings
    from horolab.audio.stream import to_float

    want, _ = sf.read(path, dtype="float64")
    np.testing.assert_array_equal(to_float(got), want)


def test_a_streaming_header_of_unknown_length_reads_to_the_end():
    pcm = (np.arange(1000, dtype="<i2") * 7).tobytes()
    fmt_chunk = struct.pack("<HHIIHH", 1, 1, 8000, 16000, 2, 16)
    head = b"RIFF" + struct.pack("<I", 0xFFFFFFFF) + b"WAVE"
    head += b"fmt " + struct.pack("<I", 16) + fmt_chunk
    head += b"LIST" + struct.pack("<I", 3) + b"abc\x00"  # an odd-sized chunk, padded
    head += b"data" + struct.pack("<I", 0xFFFFFFFF)
    stream = io.BytesIO(head + pcm)
    fmt = read_wav_header(stream)
    assert fmt.declared_bytes is None
    report = StreamReport(fmt)
    got = np.concatenate(list(iter_stream(stream, fmt, report)))
    np.testing.assert_array_equal(got[:, 0], np.arange(1000) * 7)
    assert not report.warnings


def test_unsupported_wav_encodings_are_user_errors():
    fmt_chunk = struct.pack("<HHIIHH", 7, 1, 8000, 8000, 1, 8)  # mu-law
    data = b"RIFF\x00\x00\x00\x00WAVEfmt " + struct.pack("<I", 16) + fmt_chunk + b"data\x00\x00"
    with pytest.raises(HorolabError, match="not supported"):
        read_wav_header(io.BytesIO(data + b"\x00\x00"))
