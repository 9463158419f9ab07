"""A dataset root on any fsspec filesystem (a local folder, `file://...`, `memory://...`, ...).

Paths given to a `Store` are relative to its root, with `/` separators. On a local filesystem
files are fsynced and folders renamed with `os.replace`, so a rename is atomic; on other
filesystems a rename may not be, which is why a sample only counts once its manifest line exists.
"""
from __future__ import annotations

import os
import posixpath
from collections.abc import Mapping

import fsspec
from fsspec.implementations.local import LocalFileSystem

__all__ = ["Store"]


class Store:
    """Read and write files under `url` (a path or an fsspec URL)."""

    def __init__(self, url: str | os.PathLike) -> None:
        self.url = os.fspath(url)
        self.fs, self.root = fsspec.core.url_to_fs(self.url)
        self.local = isinstance(self.fs, LocalFileSystem)

    def path(self, rel: str = "") -> str:
        """The filesystem path of `rel`."""
        return posixpath.join(self.root, rel) if rel else self.root

    def exists(self, rel: str) -> bool:
        return self.fs.exists(self.path(rel))

    def isdir(self, rel: str) -> bool:
        return self.fs.isdir(self.path(rel))

    def listdir(self, rel: str = "") -> list[str]:
        """Names (not paths) of the entries of folder `rel`, sorted; [] when it does not exist."""
        if not self.isdir(rel):
            return []
        return sorted(posixpath.basename(p.rstrip("/")) for p in self.fs.ls(self.path(rel), detail=False))

    def files(self, rel: str) -> list[str]:
        """Every file below folder `rel`, as paths relative to that folder, sorted."""
        base = self.path(rel).rstrip("/") + "/"
        return sorted(p[len(base):] if p.startswith(base) else posixpath.relpath(p, base)
                      for p in self.fs.find(self.path(rel)))

    def read_bytes(self, rel: str) -> bytes:
        return self.fs.cat_file(self.path(rel))

    def size(self, rel: str) -> int:
        return int(self.fs.size(self.path(rel)))

    def makedirs(self, rel: str = "") -> None:
        self.fs.makedirs(self.path(rel), exist_ok=True)

    def remove(self, rel: str) -> None:
        """Delete a file or a folder tree (nothing when absent)."""
        if self.exists(rel):
            self.fs.rm(self.path(rel), recursive=True)

    def _write(self, path: str, data: bytes) -> None:
        with self.fs.open(path, "wb") as f:
            f.write(data)
            if self.local:
                f.flush()
                os.fsync(f.fileno())

    def _rename(self, src: str, dst: str) -> None:
        if self.local:
            os.replace(src, dst)
            fd = os.open(posixpath.dirname(dst), os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
        else:
            self.fs.mv(src, dst, recursive=True)

    def write_bytes(self, rel: str, data: bytes) -> None:
        """Write one file atomically (temporary name in the same folder, then rename)."""
        self.makedirs(posixpath.dirname(rel))
        tmp = self.path(posixpath.join(posixpath.dirname(rel), f".{posixpath.basename(rel)}.tmp-{os.getpid()}"))
        self._write(tmp, data)
        self._rename(tmp, self.path(rel))

    def write_tree(self, rel: str, files: Mapping[str, bytes], temp_name: str) -> None:
        """Write `files` (relative path -> bytes) into folder `temp_name`, then rename it to `rel`
        (replacing an existing `rel`), so `rel` appears complete or not at all."""
        self.remove(temp_name)
        self.makedirs(temp_name)
        for name, data in sorted(files.items()):
            target = posixpath.join(temp_name, name)
            self.makedirs(posixpath.dirname(target))
            self._write(self.path(target), data)
        self.remove(rel)
        self._rename(self.path(temp_name), self.path(rel))

    def append_line(self, rel: str, line: str) -> None:
        """Append one line (a newline is added) and flush it to storage."""
        if "\n" in line:
            raise ValueError("line: must not contain a newline")
        with self.fs.open(self.path(rel), "ab") as f:
            f.write(line.encode("utf-8") + b"\n")
            if self.local:
                f.flush()
                os.fsync(f.fileno())
