#!/usr/bin/env python3
"""Fails if a source file includes a header of a folder it may not depend on.

Every target includes from the repository root ("server/nav/navigator.hpp"), so the compiler
alone would let a lower layer include a higher one's header; the link catches only what is
called. This table is the one-way dependency graph of docs/architecture.md: a folder may include
its own headers and those of the folders listed for it. Tests and benchmarks may include
anything.
"""
import pathlib
import re
import sys

# folder -> folders of ours it may include (besides itself). Sub-folders of a listed folder
# are allowed unless they have a row of their own ("hardware" covers hardware/rmp, ...).
ALLOWED = {
    "controller": [],
    "controller/tools": ["controller"],
    "maps": ["controller"],
    "localization": ["controller", "maps"],
    "hardware": ["controller", "maps"],
    "hardware/tools": ["controller", "maps", "hardware"],
    "server/security": [],
    "server/logging": [],
    "server/params": ["controller"],
    "server/protocol": ["controller", "server/params"],
    "server/nav": ["controller", "maps", "localization", "hardware", "server/params",
                   "server/protocol"],
    # MCAP writer (needs nothing) and the Foxglove encoding of a TelemetryFrame and the map.
    "server/recording": ["controller", "maps", "server/params", "server/protocol"],
    "server/runtime": ["controller", "maps", "localization", "hardware", "server/params",
                       "server/protocol", "server/nav", "server/security", "server/logging",
                       "server/recording"],
    "server/api": ["controller", "maps", "localization", "hardware", "server/params",
                   "server/protocol", "server/nav", "server/runtime", "server/security",
                   "server/logging", "server/recording"],
    "server/mission": ["controller", "maps", "localization", "hardware", "server/params",
                       "server/protocol", "server/nav", "server/runtime", "server/security",
                       "server/logging", "server/recording"],
    "server/tools": ["controller", "controller/tools", "maps", "hardware", "server/params",
                     "server/protocol", "server/nav", "server/runtime", "server/mission"],
    # main.cpp: the process, which may use every folder of server/.
    "server": ["controller", "maps", "localization", "hardware", "server/params",
               "server/protocol", "server/nav", "server/runtime", "server/api",
               "server/security", "server/logging", "server/recording"],
}
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)


def owner(rel: str) -> str:
    """The most specific ALLOWED row that contains `rel` (a path relative to the root)."""
    parts = pathlib.PurePosixPath(rel).parent.parts
    for n in range(len(parts), 0, -1):
        key = "/".join(parts[:n])
        if key in ALLOWED:
            return key
    return ""


def main() -> int:
    root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ".").resolve()
    bad = []
    checked = 0
    for path in sorted(root.glob("*/**/*.[ch]pp")):
        rel = path.relative_to(root).as_posix()
        if rel.split("/")[0] in ("tests", "bench", "build") or "node_modules" in rel:
            continue
        here = owner(rel)
        if not here:
            continue
        checked += 1
        for header in INCLUDE.findall(path.read_text(encoding="utf-8", errors="replace")):
            target = owner(header)
            if not target or target == here or target in ALLOWED[here]:
                continue
            # A sub-folder of an allowed folder without a row of its own is covered.
            if any(target.startswith(a + "/") for a in ALLOWED[here]):
                continue
            bad.append(f"{rel}: includes {header} ({here} may not depend on {target})")
    if checked < 100:
        print(f"check_layers: only {checked} files found under {root}: wrong root?")
        return 1
    for line in bad:
        print(line)
    print(f"check_layers: {checked} files, {len(bad)} include(s) against the layering")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
