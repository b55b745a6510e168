"""What this machine can give a computation: memory available now."""
from __future__ import annotations

import os


def available_memory_bytes() -> int | None:
    """Memory available to a new allocation without swapping, bytes (Linux ``MemAvailable``;
    elsewhere the free physical pages); None when the platform tells neither."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, ValueError, OSError):
        return None
