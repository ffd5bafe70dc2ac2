"""Hostile result files: ``SimulationResult.load`` refuses every malformed, oversized or foreign file with a
``ResultFileError`` naming the member, before inflating anything large; files written by ``save`` load back.
"""

from __future__ import annotations

import dataclasses
import io
import json
import os
import pickle
import struct
import threading
import tracemalloc
import zipfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import jumpbot_pin
from jumpbot_pin.errors import InvalidArgumentError, JumpbotError, ResultFileError
from jumpbot_pin.simulation import SimulationResult, events, simulate
from jumpbot_pin.simulation import result_file as result_module
from jumpbot_pin.simulation.events import LiftoffDetails

ROBOT = jumpbot_pin.load(actuators="ideal")
SETTINGS = settings(
    max_examples=40, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
#: written by the previous release (f459265): a 0.05 m jump, 0.45 s at 250 Hz, saved with its format
OLD_FILE = Path(__file__).parent / "support" / "previous_release_result.npz"
FLOATS = ("t", "q", "v", "tau", "grf", "com", "com_velocity", "zmp", "energy")
COLUMNS = {"q": 6, "v": 6, "tau": 3, "grf": 2, "com": 2, "com_velocity": 2}
MEMBERS = (*FLOATS, "phase", "torque_clips", "_meta")


def _drop() -> SimulationResult:
    """A short drop: touchdown (Eq. 2), a lift-off at once, a ground phase, torque clips and "end"."""
    q0 = np.array([0.0, 0.03, 0.3, -0.5, 0.9, -0.4])

    def controller(t, phase, q, v):
        return np.array([0.0, 30.0 if t < 0.004 else 0.0, 0.0]) + 50.0 * (q0[3:] - q[3:]) - v[3:]

    return simulate(ROBOT, controller, q0, np.zeros(6), 0.12, "air", stop_on=())


RESULT = _drop()


@pytest.fixture()
def saved(tmp_path) -> Path:
    return RESULT.save(tmp_path / "run")


def members(path: Path) -> dict[str, np.ndarray]:
    with np.load(path, allow_pickle=False) as data:
        return {name: data[name] for name in data.files}


def meta_of(path: Path) -> dict:
    return json.loads(str(members(path)["_meta"]))


def rewrite(path: Path, **changes) -> Path:
    """The file at ``path`` with members replaced (None: removed) or added, written by np.savez."""
    arrays = members(path)
    for name, value in changes.items():
        if value is None:
            arrays.pop(name)
        else:
            arrays[name] = value
    out = path.with_name("changed.npz")
    np.savez(out, **arrays)
    return out


def with_meta(path: Path, meta) -> Path:
    text = meta if isinstance(meta, str) else json.dumps(meta)
    return rewrite(path, _meta=np.array(text))


def refused(path, member, *words) -> ResultFileError:
    """Load ``path`` expecting a ResultFileError about ``member`` whose message holds ``words``."""
    with pytest.raises(ResultFileError) as info:
        SimulationResult.load(path)
    error = info.value
    assert error.member == member, str(error)
    assert isinstance(error, InvalidArgumentError) and isinstance(error, JumpbotError)
    assert error.argument == "path" and error.path == str(path)
    if member is not None:
        assert f"member '{member}'" in str(error)
    for word in words:  # (in the problem: the path holds the test's name)
        assert word in error.problem, str(error)
    return error


def npy_bytes(array: np.ndarray, version=(1, 0)) -> bytes:
    buffer = io.BytesIO()
    np.lib.format.write_array(buffer, array, version=version, allow_pickle=True)
    return buffer.getvalue()


def raw_zip(path: Path, entries: dict[str, bytes], compression=zipfile.ZIP_STORED) -> Path:
    with zipfile.ZipFile(path, "w", compression=compression) as archive:
        for name, data in entries.items():
            archive.writestr(name, data)
    return path


def raw_entries(path: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(path) as archive:
        return {info.filename: archive.read(info) for info in archive.infolist()}


def patch_directory(path: Path, member: str, offset: int, fmt: str, value) -> Path:
    """Overwrite one field of ``member``'s central-directory entry (offset from the entry's signature)."""
    data = bytearray(path.read_bytes())
    with zipfile.ZipFile(path) as archive:
        start = archive.start_dir
    name = member.encode()
    at = data.index(b"PK\x01\x02", start)
    while data[at + 46 : at + 46 + len(name)] != name:
        at = data.index(b"PK\x01\x02", at + 4)
    struct.pack_into(fmt, data, at + offset, value)
    out = path.with_name("patched.npz")
    out.write_bytes(bytes(data))
    return out


# -- what must load ----------------------------------------------------------------------------------
def assert_same(loaded: SimulationResult, original: SimulationResult) -> None:
    for name in SimulationResult._ARRAYS:
        np.testing.assert_array_equal(getattr(loaded, name), getattr(original, name))
        assert getattr(loaded, name).dtype == np.asarray(getattr(original, name)).dtype
    assert loaded.events == original.events and loaded.settings == original.settings
    assert loaded.run_id == original.run_id


def test_files_written_by_save_load_back_exactly(saved):
    assert {e.kind for e in RESULT.events} >= {"touchdown", "torque_limit", "end"}
    loaded = SimulationResult.load(saved)
    assert_same(loaded, RESULT)
    assert loaded.run_id is None and len(loaded) == len(RESULT) and repr(loaded) == repr(RESULT)


def test_the_previous_releases_file_still_loads():
    result = SimulationResult.load(OLD_FILE)
    assert result.run_id is None and len(result) == 118 and result.end_reason == "t_final"
    assert [e.kind for e in result.events] == ["liftoff", "touchdown", "end"]
    liftoff = result.first_event("liftoff")
    assert isinstance(liftoff.details, LiftoffDetails) and liftoff.details["Fz"] == liftoff.details.Fz
    assert result.settings["control_rate"] == 250.0 and result.phase[0] == "ground"


def test_run_id_is_kept_in_the_metadata_and_read_back(saved, tmp_path):
    path = RESULT.save(tmp_path / "with_id", run_id="2026-01-02T03-04-05-abc")
    assert meta_of(path)["run_id"] == "2026-01-02T03-04-05-abc"
    loaded = SimulationResult.load(path)
    assert loaded.run_id == "2026-01-02T03-04-05-abc"
    again = SimulationResult.load(loaded.save(tmp_path / "again"))  # saving a loaded result keeps it
    assert again.run_id == "2026-01-02T03-04-05-abc"
    # without a run id the metadata is what the previous release wrote: no key at all
    assert list(meta_of(saved)) == ["format", "events", "settings"]
    with pytest.raises(InvalidArgumentError) as info:
        RESULT.save(tmp_path / "bad", run_id=42)
    assert info.value.argument == "run_id"
    refused(with_meta(saved, {**meta_of(saved), "run_id": 42}), "_meta", "run_id")


def test_compressed_fortran_and_big_endian_files_load(saved, tmp_path):
    arrays = members(saved)
    out = tmp_path / "compressed.npz"
    np.savez_compressed(out, **arrays)
    assert_same(SimulationResult.load(out), RESULT)
    odd = {**arrays, "q": np.asfortranarray(arrays["q"]), "v": arrays["v"].astype(">f8")}
    odd["torque_clips"] = arrays["torque_clips"].astype(np.int32)
    np.savez(out, **odd)
    loaded = SimulationResult.load(out)
    np.testing.assert_array_equal(loaded.q, RESULT.q)
    np.testing.assert_array_equal(loaded.v, RESULT.v)
    assert loaded.v.dtype == np.float64 and loaded.v.dtype.isnative and loaded.torque_clips.dtype == np.int64


def test_a_result_without_rows_or_events_round_trips(tmp_path):
    columns = {n: np.zeros((0, COLUMNS[n])) if n in COLUMNS else np.zeros(0) for n in FLOATS}
    empty = SimulationResult(phase=np.array([], dtype="U6"), **columns)
    loaded = SimulationResult.load(empty.save(tmp_path / "empty"))
    assert len(loaded) == 0 and loaded.events == [] and "no rows" in repr(loaded)


# -- the archive -------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "content", [b"", b"not a zip at all", b"PK\x03\x04" + b"\0" * 100, b"\x93NUMPY" + b"\0" * 50]
)
def test_files_that_are_not_zip_archives_are_refused(tmp_path, content):
    path = tmp_path / "x.npz"
    path.write_bytes(content)
    refused(path, None, "not a zip archive")


def test_missing_files_directories_and_fifos_are_refused_without_blocking(tmp_path):
    refused(tmp_path / "nothing.npz", None, "unreadable")
    refused(tmp_path, None, "not a regular file")
    fifo = tmp_path / "fifo.npz"
    os.mkfifo(fifo)
    outcome = []
    reader = threading.Thread(target=lambda: outcome.append(_load_error(fifo)), daemon=True)
    reader.start()
    reader.join(timeout=5.0)
    if reader.is_alive():  # unblock the reader before failing
        with open(fifo, "wb"):
            pass
        pytest.fail("loading a FIFO blocked")
    assert isinstance(outcome[0], ResultFileError) and "not a regular file" in str(outcome[0])


def _load_error(path):
    try:
        SimulationResult.load(path)
    except Exception as exc:  # (returned to the test's thread)
        return exc
    return None


@SETTINGS
@given(cut=st.integers(min_value=0, max_value=10**9))
def test_truncated_files_are_refused(tmp_path_factory, cut):
    data = RESULT.save(tmp_path_factory.mktemp("cut") / "run").read_bytes()
    path = tmp_path_factory.getbasetemp() / "truncated.npz"
    path.write_bytes(data[: cut % len(data)])
    error = refused(path, None)
    assert "not a zip archive" in str(error)


@SETTINGS
@given(
    flips=st.lists(st.tuples(st.integers(0, 10**9), st.integers(1, 255)), min_size=1, max_size=4),
    cut=st.integers(0, 400),
)
def test_corrupted_bytes_give_a_result_or_a_result_file_error(tmp_path_factory, flips, cut):
    """Never a bare BadZipFile, KeyError, ValueError, zlib.error, struct.error, RecursionError."""
    data = bytearray(RESULT.save(tmp_path_factory.mktemp("flip") / "run").read_bytes())
    for at, mask in flips:
        data[at % len(data)] ^= mask
    path = tmp_path_factory.getbasetemp() / "corrupted.npz"
    path.write_bytes(bytes(data[: len(data) - cut]))
    try:
        loaded = SimulationResult.load(path)
    except ResultFileError as error:
        assert error.member is None or error.member in str(error)
    else:
        assert len(loaded) == len(RESULT) and repr(loaded)


def test_a_missing_member_is_named(saved):
    for name in MEMBERS:
        refused(rewrite(saved, **{name: None}), name, "missing")


@pytest.mark.parametrize("extra", ["evil.npy", "t.txt", "notes/", "t"])
def test_an_extra_member_is_named(saved, tmp_path, extra):
    entries = raw_entries(saved)
    entries[extra] = npy_bytes(np.zeros(3)) if extra.endswith(".npy") else b"hello"
    refused(raw_zip(tmp_path / "extra.npz", entries), extra, "unknown member")


def test_a_member_given_twice_is_refused(saved, tmp_path):
    entries = list(raw_entries(saved).items()) + [("q.npy", npy_bytes(np.zeros((3, 6))))]
    path = tmp_path / "twice.npz"
    with pytest.warns(UserWarning, match="Duplicate name"), zipfile.ZipFile(path, "w") as archive:
        for name, data in entries:
            archive.writestr(name, data)
    refused(path, "q", "twice")


@pytest.mark.parametrize("method", [zipfile.ZIP_BZIP2, zipfile.ZIP_LZMA])
def test_members_compressed_otherwise_than_deflate_are_refused(saved, tmp_path, method):
    path = raw_zip(tmp_path / "other.npz", raw_entries(saved), compression=method)
    refused(path, "_meta", "deflate")  # (the first member savez writes)


def test_encrypted_members_are_refused(saved):
    refused(patch_directory(saved, "zmp.npy", 8, "<H", 0x1), "zmp", "encrypted")


def test_a_stored_member_whose_sizes_disagree_is_refused(saved):
    refused(patch_directory(saved, "energy.npy", 24, "<I", 10**6), "energy", "not its data")


# -- sizes, checked before anything is inflated ------------------------------------------------------
def forbid_inflating(monkeypatch) -> None:
    """From now on, fail the test if any member is opened (inflated) at all."""

    def forbidden(*args, **kwargs):
        raise AssertionError("a member was opened before the sizes were refused")

    monkeypatch.setattr(zipfile.ZipFile, "open", forbidden)


def test_a_zip_bomb_is_refused_from_its_directory(saved, tmp_path, monkeypatch):
    monkeypatch.setattr(result_module, "MAX_RESULT_BYTES", 2**20)  # small cap: the test stays fast
    arrays = members(saved)
    n = 30_000  # 30 000 rows of zeros: 1.4 MiB in q alone, ~1.4 KiB compressed
    bomb = {name: np.zeros((n, COLUMNS[name]) if name in COLUMNS else n) for name in FLOATS}
    bomb |= {"t": np.arange(n) * 1e-3, "phase": np.full(n, "air"), "_meta": arrays["_meta"]}
    bomb["torque_clips"] = arrays["torque_clips"]
    path = tmp_path / "bomb.npz"
    np.savez_compressed(path, **bomb)
    assert path.stat().st_size < 100_000
    forbid_inflating(monkeypatch)
    refused(path, "q", "declares", "above the cap")
    # members each under the cap, together over it
    monkeypatch.setattr(result_module, "MAX_RESULT_BYTES", 5 * 2**20)
    refused(path, None, "MAX_RESULT_BYTES")


def test_a_directory_claiming_gigabytes_is_refused_without_allocating(saved, monkeypatch):
    path = patch_directory(saved, "q.npy", 24, "<I", 0xFFFFFFF0)  # uncompressed size: ~4 GiB
    forbid_inflating(monkeypatch)
    tracemalloc.start()
    try:
        refused(path, "q")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 5 * 2**20


def test_a_compression_ratio_deflate_cannot_give_is_refused(saved, tmp_path, monkeypatch):
    path = tmp_path / "deflated.npz"
    np.savez_compressed(path, **members(saved))
    with zipfile.ZipFile(path) as archive:
        packed = archive.getinfo("grf.npy").compress_size
    lying = patch_directory(path, "grf.npy", 24, "<I", (result_module.MAX_COMPRESSION_RATIO + 1) * packed)
    forbid_inflating(monkeypatch)
    refused(lying, "grf", "zip bomb")


def test_an_oversized_meta_is_refused(saved, monkeypatch):
    monkeypatch.setattr(result_module, "MAX_META_BYTES", 1000)
    forbid_inflating(monkeypatch)
    refused(saved, "_meta", "above the cap of 1000")


def test_an_end_record_announcing_many_members_is_refused(saved, monkeypatch):
    data = bytearray(saved.read_bytes())
    at = data.rindex(b"PK\x05\x06")
    struct.pack_into("<HH", data, at + 8, 60_000, 60_000)
    saved.write_bytes(bytes(data))
    forbid_inflating(monkeypatch)
    monkeypatch.setattr(zipfile.ZipFile, "_RealGetContents", lambda self: pytest.fail("directory read"))
    refused(saved, None, "60000 members")


# -- the members' headers and values ---------------------------------------------------------------
@pytest.mark.parametrize("name", FLOATS)
def test_arrays_of_the_wrong_shape_are_named(saved, name):
    n = len(RESULT)
    right = (n, COLUMNS[name]) if name in COLUMNS else (n,)
    for shape in [(), (n + 1,), (n - 1,), (n, 1), (1, n), (n, 7), (n, 3, 2), (0,), (n, 0), (n, 6, 1)]:
        if shape != right and not (name == "t" and len(shape) == 1):
            refused(rewrite(saved, **{name: np.zeros(shape)}), name, "shape", "N = len(t)")


def test_the_row_count_is_ts_and_the_first_member_that_disagrees_is_named(saved):
    n = len(RESULT)
    refused(rewrite(saved, t=np.arange(n + 1) * 1e-3), "phase", "shape", f"({n + 1},)")
    refused(rewrite(saved, phase=np.full(n - 1, "air")), "phase", "shape", f"({n},)")
    refused(rewrite(saved, energy=np.zeros(n + 1)), "energy", "shape")
    refused(rewrite(saved, torque_clips=np.zeros(4, dtype=np.int64)), "torque_clips", "(3,)")
    refused(rewrite(saved, _meta=np.array(["{}", "{}"])), "_meta", "shape (2,); expected ()")


@SETTINGS
@given(name=st.sampled_from(FLOATS), shape=st.lists(st.integers(0, 12), max_size=3).map(tuple))
def test_any_other_shape_is_refused(tmp_path_factory, name, shape):
    n = len(RESULT)
    right = (n, COLUMNS[name]) if name in COLUMNS else (n,)
    if shape == right or (name == "t" and len(shape) == 1):
        return
    path = RESULT.save(tmp_path_factory.mktemp("shape") / "run")
    refused(rewrite(path, **{name: np.ones(shape)}), name, "shape")


@pytest.mark.parametrize(
    "dtype", [np.float32, np.float16, np.longdouble, np.int64, np.complex128, np.bool_, "U8", "S8", "M8[s]"]
)
def test_float_members_of_another_dtype_are_named(saved, dtype):
    for name in ("t", "q", "zmp"):
        refused(rewrite(saved, **{name: np.zeros(getattr(RESULT, name).shape, dtype)}), name, "dtype")


def test_phase_torque_clips_and_meta_of_another_dtype_are_named(saved):
    n = len(RESULT)
    refused(rewrite(saved, phase=RESULT.phase.astype("S6")), "phase", "dtype")
    refused(rewrite(saved, phase=np.zeros(n)), "phase", "dtype")
    refused(rewrite(saved, torque_clips=np.zeros(3)), "torque_clips", "dtype")
    refused(rewrite(saved, _meta=np.array(b"{}")), "_meta", "dtype")
    records = np.zeros(n, dtype=[("a", "f8")])
    refused(rewrite(saved, t=records), "t", "records")


class _Payload:
    """An object whose unpickling would leave a mark."""

    ran = False

    def __reduce__(self):
        return (_mark, ())


def _mark():
    _Payload.ran = True
    return 0.0


@pytest.mark.parametrize("name", ["t", "phase", "q", "torque_clips", "_meta"])
def test_object_arrays_are_refused_and_never_unpickled(saved, tmp_path, name):
    entries = raw_entries(saved)
    objects = np.empty(3 if name == "torque_clips" else () if name == "_meta" else len(RESULT), dtype=object)
    objects[...] = _Payload()
    entries[f"{name}.npy"] = npy_bytes(objects)
    _Payload.ran = False
    refused(raw_zip(tmp_path / "pickle.npz", entries), name, "pickles")
    assert not _Payload.ran


def test_headers_that_lie_about_the_data_are_named(saved, tmp_path):
    entries = raw_entries(saved)
    good = entries["energy.npy"]
    for name, data, words in [
        ("energy.npy", good[:-8], ("bytes of data",)),  # one value short of its header
        ("energy.npy", good + b"\0" * 8, ("bytes of data",)),
        ("energy.npy", b"hello, not an npy file", ("unreadable",)),
        ("energy.npy", good[:64], ("malformed .npy header",)),  # the header itself cut
        ("zmp.npy", npy_bytes(RESULT.zmp, version=(3, 0)), ("version",)),
    ]:
        path = raw_zip(tmp_path / "lie.npz", {**entries, name: data})
        refused(path, name[:-4], *words)


def raw_npy(header: str, data: bytes = b"") -> bytes:
    return b"\x93NUMPY\x01\x00" + struct.pack("<H", len(header)) + header.encode("latin1") + data


@pytest.mark.parametrize(
    ("header", "words"),
    [
        ("{'descr': '<f8', 'fortran_order': False, 'shape': (1,", ("malformed",)),  # (tokenize's error)
        ("{'descr': '<f8', 'fortran_order': False, 'shape': (1,)} +", ("malformed",)),  # (a SyntaxError)
        ("{b'descr': '<f8', 'fortran_order': False, 'shape': (3,)}", ("malformed",)),  # (a TypeError)
        ("{'descr': '<f8', 'fortran_order': False, 'shape': " + "(" * 300 + ")" * 300 + "}", ("malformed",)),
        ("{'descr': '<f8', 'fortran_order': False, 'shape': (10**30,)}", ("malformed",)),
        ("{'descr': '<U99999999999', 'fortran_order': False, 'shape': (3,)}", ("malformed",)),
        ("{'descr': '<f8', 'fortran_order': False, 'shape': (-5,)}", ("shape",)),
        ("{'descr': '<f8', 'fortran_order': False, 'shape': (99999999999,)}", ("bytes of data",)),
        ("{'descr': '<f8', 'fortran_order': 1, 'shape': (3,)}", ("malformed",)),
    ],
)
def test_malformed_npy_headers_are_named(saved, tmp_path, header, words):
    entries = {**raw_entries(saved), "t.npy": raw_npy(header, b"\0" * 24)}
    refused(raw_zip(tmp_path / "header.npz", entries), "t", *words)


def test_invalid_unicode_in_a_string_member_is_refused(saved, tmp_path):
    entries = raw_entries(saved)
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(header, {"descr": "<U2", "fortran_order": False, "shape": ()})
    entries["_meta.npy"] = header.getvalue() + struct.pack("<II", 0x7B, 0x110000)
    refused(raw_zip(tmp_path / "unicode.npz", entries), "_meta", "unicode")


@pytest.mark.parametrize(
    ("change", "words"),
    [
        (lambda t: t[::-1].copy(), ("decreases at row",)),
        (lambda t: np.r_[t[:5], t[3], t[6:]], ("decreases at row 5",)),
        (lambda t: np.r_[np.nan, t[1:]], ("non-finite", "[0]")),
        (lambda t: np.r_[t[:-1], np.inf], ("non-finite",)),
        (lambda t: np.r_[-np.inf, t[1:]], ("non-finite",)),
    ],
)
def test_times_must_be_finite_and_non_decreasing(saved, change, words):
    refused(rewrite(saved, t=change(np.array(RESULT.t))), "t", *words)


@pytest.mark.parametrize("bad", ["water", "", "Ground", "air ", "grou"])
def test_an_unknown_phase_is_named_with_its_row(saved, bad):
    phase = np.array(RESULT.phase, dtype="U6")
    phase[7] = bad
    refused(rewrite(saved, phase=phase), "phase", "unknown phase", "row 7")


def test_negative_torque_clip_counts_are_refused(saved):
    refused(rewrite(saved, torque_clips=np.array([0, -1, 2])), "torque_clips", "non-negative")
    refused(rewrite(saved, torque_clips=np.array([0, 2**63, 2], dtype=np.uint64)), "torque_clips")


# -- the metadata ------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("meta", "words"),
    [
        ("{not json", ("not JSON",)),
        ("", ("not JSON",)),
        ("[" * 100_000 + "]" * 100_000, ("not JSON", "RecursionError")),
        ('{"a":' * 50_000 + "1" + "}" * 50_000, ("not JSON",)),
        ("1" * 5000, ("not JSON",)),
        ("[]", ("JSON object",)),
        ('"jumpbot-simulation-1"', ("JSON object",)),
        ("null", ("JSON object",)),
    ],
)
def test_meta_that_is_not_a_json_object_is_refused(saved, meta, words):
    refused(with_meta(saved, meta), "_meta", *words)


def nested(depth: int):
    value: list = []
    for _ in range(depth):
        value = [value]
    return value


def test_meta_nested_too_deep_is_refused_even_when_json_reads_it(saved):
    meta = meta_of(saved)
    refused(with_meta(saved, {**meta, "settings": {**meta["settings"], "x": nested(200)}}), "_meta", "deep")
    ok = {**meta, "settings": {**meta["settings"], "x": nested(result_module.MAX_JSON_DEPTH - 3)}}
    assert SimulationResult.load(with_meta(saved, ok)).settings["x"] == ok["settings"]["x"]


@pytest.mark.parametrize(
    ("change", "words"),
    [
        (lambda m: {**m, "format": "jumpbot-simulation-2"}, ("unknown result format",)),
        (lambda m: {k: v for k, v in m.items() if k != "format"}, ("unknown result format None",)),
        (lambda m: {**m, "extra": 1}, ("unknown key 'extra'",)),
        (lambda m: {**m, "events": {}}, ("'events' a list",)),
        (lambda m: {k: v for k, v in m.items() if k != "events"}, ("'events' a list",)),
        (lambda m: {**m, "settings": []}, ("'settings' an object",)),
        (lambda m: {**m, "settings": None}, ("'settings' an object",)),
    ],
)
def test_meta_with_wrong_keys_or_types_is_refused(saved, change, words):
    refused(with_meta(saved, change(meta_of(saved))), "_meta", *words)


def event_changed(path: Path, i: int, entry) -> Path:
    meta = meta_of(path)
    meta["events"][i] = entry
    return with_meta(path, meta)


@pytest.mark.parametrize(
    ("entry", "words"),
    [
        ("liftoff", ("[time, kind, details]",)),
        ([0.01, "end"], ("[time, kind, details]",)),
        ([0.01, "end", {"reason": "t_final"}, 1], ("[time, kind, details]",)),
        ([float("nan"), "end", {"reason": "t_final"}], ("time nan",)),
        ([float("inf"), "end", {"reason": "t_final"}], ("time inf",)),
        (["0.01", "end", {"reason": "t_final"}], ("not a finite number",)),
        ([True, "end", {"reason": "t_final"}], ("not a finite number",)),
        ([10**400, "end", {"reason": "t_final"}], ("not a finite number",)),
        ([0.001, "explosion", {}], ("unknown event kind 'explosion'",)),
        ([0.001, ["end"], {}], ("unknown event kind",)),
        ([0.001, "end", "t_final"], ("bad details", "not a JSON object")),
        ([0.001, "end", {}], ("bad details", "reason")),
        ([0.001, "end", {"reason": "t_final", "why": 1}], ("bad details", "why")),
        ([0.001, "end", {"reason": "boredom"}], ("bad details", "boredom")),
        ([0.001, "end", {"reason": 3}], ("bad details",)),
        ([0.001, "touchdown", {"x": 0.0}], ("bad details",)),
        (
            [0.001, "touchdown", {"x": "left", "tip_velocity": [0, -1], "impulse": [0, 1], "energy_loss": 1}],
            ("bad details", "x = 'left'"),
        ),
        (
            [0.001, "touchdown", {"x": 0, "tip_velocity": [0], "impulse": [0, 1], "energy_loss": 1}],
            ("bad details", "tip_velocity"),
        ),
        ([0.001, "heel_contact", {"point": "heel", "x": 0, "phase": "water"}], ("bad details", "water")),
        ([0.001, "slip", {"Fx": 1, "Fz": 1, "ratio": 1, "mu": 1, "at_sample": "yes"}], ("at_sample",)),
        ([0.001, "torque_limit", {"joint": 2, "requested": 30, "limit": 20}], ("joint = 2",)),
        ([0.001, "liftoff", {"Fx": [1], "Fz": 0, "x": 0}], ("Fx",)),
    ],
)
def test_a_bad_event_is_named_by_its_index(saved, entry, words):
    refused(event_changed(saved, 0, entry), "_meta", "events[0]", *words)


def test_events_out_of_time_order_are_refused(saved):
    meta = meta_of(saved)
    meta["events"] = [meta["events"][-1], *meta["events"][:-1]]  # "end" (the last time) first
    refused(with_meta(saved, meta), "_meta", "events[1]", "time order")


def test_every_details_field_has_a_type_the_loader_checks():
    """A new details field of a new type must be taught to the loader (else its files would not load)."""
    classes = [getattr(events, name) for name in events.__all__]
    details = [c for c in classes if dataclasses.is_dataclass(c) and issubclass(c, events.EventDetails)]
    assert len(details) >= 8
    for cls in details:
        for f in dataclasses.fields(cls):
            assert f.type in result_module.FIELD_TYPES, (cls.__name__, f.name, f.type)


json_values = st.recursive(
    st.none() | st.booleans() | st.floats() | st.integers() | st.text(max_size=8),
    lambda children: (
        st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=6), children, max_size=4)
    ),
    max_leaves=20,
)


@SETTINGS
@given(events_=st.lists(st.tuples(json_values, json_values, json_values) | json_values, max_size=4))
def test_random_event_lists_give_a_result_or_a_result_file_error(tmp_path_factory, events_):
    path = RESULT.save(tmp_path_factory.mktemp("events") / "run")
    meta = {**meta_of(path), "events": [list(e) if isinstance(e, tuple) else e for e in events_]}
    try:
        loaded = SimulationResult.load(with_meta(path, meta))
    except ResultFileError as error:
        assert error.member == "_meta"
    else:
        assert all(isinstance(e.details, events.EventDetails) for e in loaded.events)
        assert [e.time for e in loaded.events] == sorted(e.time for e in loaded.events)


@SETTINGS
@given(
    details=st.dictionaries(
        st.sampled_from(["x", "tip_velocity", "impulse", "energy_loss", "forced"]), json_values
    )
)
def test_random_touchdown_details_load_typed_or_are_refused(tmp_path_factory, details):
    path = RESULT.save(tmp_path_factory.mktemp("details") / "run")
    try:
        loaded = SimulationResult.load(event_changed(path, 0, [0.0, "touchdown", details]))
    except ResultFileError as error:
        assert error.member == "_meta" and "events[0]" in str(error)
    else:
        typed = loaded.events[0].details
        assert isinstance(typed.x, (int, float)) and len(typed.tip_velocity) == 2
        assert isinstance(typed.forced, bool)


def test_result_file_errors_pickle_with_their_attributes(saved):
    error = refused(rewrite(saved, q=None), "q", "missing")
    again = pickle.loads(pickle.dumps(error))
    assert type(again) is ResultFileError and str(again) == str(error)
    assert (again.path, again.member, again.problem) == (error.path, "q", "missing")
