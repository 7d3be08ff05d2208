"""File formats: PFM row order and scale sign, EXR channel Z, 16-bit PNG, atomic writes."""

import numpy as np

from clearstereo.fileio import read_exr, read_pfm, read_png, write_exr, write_pfm, write_png


def test_pfm_is_little_endian_bottom_to_top(tmp_path):
    a = np.arange(12, dtype=np.float32).reshape(3, 4)
    write_pfm(tmp_path / "a.pfm", a)
    raw = (tmp_path / "a.pfm").read_bytes()
    assert raw.startswith(b"Pf\n4 3\n-1.0\n")
    body = np.frombuffer(raw[len(b"Pf\n4 3\n-1.0\n") :], "<f4")
    assert np.array_equal(body[:4], a[-1])  # the first stored row is the bottom row
    assert np.array_equal(read_pfm(tmp_path / "a.pfm"), a)
    rgb = np.random.default_rng(0).random((5, 6, 3), dtype=np.float32)
    write_pfm(tmp_path / "c.pfm", rgb)
    assert np.array_equal(read_pfm(tmp_path / "c.pfm"), rgb)


def test_big_endian_pfm_is_read(tmp_path):
    a = np.array([[1.5, np.inf], [-2.0, 3.0]], np.float32)
    (tmp_path / "b.pfm").write_bytes(b"Pf\n2 2\n1.0\n" + np.flipud(a).astype(">f4").tobytes())
    assert np.array_equal(read_pfm(tmp_path / "b.pfm"), a)


def test_truncated_pfm_names_the_file(tmp_path):
    (tmp_path / "t.pfm").write_bytes(b"Pf\n4 4\n-1.0\n" + b"\0" * 10)
    try:
        read_pfm(tmp_path / "t.pfm")
    except ValueError as e:
        assert "t.pfm" in str(e) and "truncated" in str(e)
    else:
        raise AssertionError("no error")


def test_exr_depth_channel_is_float32(tmp_path):
    z = np.random.default_rng(1).random((7, 9)).astype(np.float32) * 10
    write_exr(tmp_path / "d.exr", {"Z": z})
    back = read_exr(tmp_path / "d.exr")
    assert list(back) == ["Z"] and back["Z"].dtype == np.float32 and np.array_equal(back["Z"], z)


def test_png_16_bit_and_no_temp_left(tmp_path):
    a = np.array([[0, 1, 65535], [300, 2, 7]], np.uint16)
    write_png(tmp_path / "i.png", a)
    assert np.array_equal(read_png(tmp_path / "i.png"), a)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["i.png"]
