"""Input files must be regular files read with a bound (core/files.read_input_bytes): a named pipe, a device, a
link to one or a folder given as ``--vehicle``, ``--controller`` or ``--road`` is refused at once with one line
and exit code 2, in ``simulate`` and in ``sweep``, and no more than the bound is ever read."""

from __future__ import annotations

import os
import threading
import time
from pathlib import Path

import pytest

from mjsusp.core.errors import InputError
from mjsusp.core.files import read_input_bytes, read_input_text

SIMULATE = ["simulate", "--controller", "passive", "--cargo", "0", "--road", "flat", "--duration", "0.01"]
SWEEP = ["sweep", "--controllers", "passive", "--cargo", "0", "--road", "flat", "--speed", "20", "--duration",
         "0.01"]  # fmt: skip


def _special_files(folder: Path, suffix: str) -> dict[str, str]:
    """A named pipe, a link to /dev/zero and a folder, each named ``*suffix`` (a road file is a .csv, a design file a
    .toml); for a vehicle or design file, /dev/zero itself too."""
    pipe, link, directory = folder / f"pipe{suffix}", folder / f"zero{suffix}", folder / f"folder{suffix}"
    os.mkfifo(pipe)
    link.symlink_to("/dev/zero")
    directory.mkdir()
    return {"a named pipe": str(pipe), "a link to /dev/zero": str(link), "a folder": str(directory)}


@pytest.mark.parametrize("command", ["simulate", "sweep"])
@pytest.mark.parametrize("option", ["--vehicle", "--controller", "--road"])
def test_a_special_file_as_an_input_is_refused_at_once_in_one_line(cli, tmp_path, command, option):
    base = SIMULATE if command == "simulate" else SWEEP
    if command == "sweep" and option == "--controller":
        option = "--controllers"
    files = _special_files(tmp_path, ".csv" if option == "--road" else ".toml")
    if option == "--vehicle":
        files["/dev/zero"] = "/dev/zero"
    for kind, path in files.items():
        args = [*base, "--out", str(tmp_path / f"out-{command}")]
        args = [path if before == option else a for before, a in zip(["", *args], args)]
        if option not in args:
            args += [option, path]
        started = time.monotonic()
        result = cli(*args)
        assert result.returncode == 2, (kind, result.stderr)
        assert time.monotonic() - started < 10, kind
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and "Traceback" not in result.stderr, (kind, result.stderr)
        assert "regular file" in lines[0] or "folder" in lines[0], (kind, lines[0])


def test_the_reader_takes_a_regular_file_within_its_bound_and_no_more(tmp_path):
    path = tmp_path / "vehicle.toml"
    path.write_bytes(b"x" * 100)
    assert read_input_bytes(path, "vehicle file", 100) == b"x" * 100
    assert read_input_text(path, "vehicle file", 100) == "x" * 100
    with pytest.raises(InputError, match=r"vehicle file .* is 101 bytes, more than the 100 it may be"):
        path.write_bytes(b"x" * 101)
        read_input_bytes(path, "vehicle file", 100)
    with pytest.raises(FileNotFoundError):
        read_input_bytes(tmp_path / "absent.toml", "vehicle file")
    link = tmp_path / "link.toml"
    link.symlink_to(path)  # through a link, the file it names
    assert read_input_bytes(link, "vehicle file", 1000) == b"x" * 101


def test_a_named_pipe_with_a_writer_waiting_is_refused_and_its_writer_not_blocked_for_ever(tmp_path):
    pipe = tmp_path / "pipe"
    os.mkfifo(pipe)
    opened = threading.Event()

    def writer():
        try:
            fd = os.open(pipe, os.O_WRONLY | os.O_NONBLOCK)
        except OSError:
            return  # no reader held it open: nothing to write to
        opened.set()
        os.close(fd)

    thread = threading.Thread(target=writer)
    with pytest.raises(InputError, match="not a regular file"):
        thread.start()
        read_input_bytes(pipe, "road file")
    thread.join(5)
    assert not thread.is_alive()
