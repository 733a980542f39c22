"""``python -m nnsmc_pin``: where the installed C++ library's files are, for a user's build.

``--cmake-dir`` prints the folder of ``nnsmc_pinConfig.cmake`` (give it to CMake as
``-Dnnsmc_pin_DIR``), ``--prefix`` a ``CMAKE_PREFIX_PATH`` entry that finds it, ``--include-dir``
the headers' folder; the command line proper is ``nnsmc-pin`` (:mod:`nnsmc_pin.cli`). As
``python -m nanobind --cmake_dir`` and ``python -m pybind11 --cmakedir`` do.
"""

from __future__ import annotations

import argparse
import sys

from nnsmc_pin.resources import cmake_dir, cmake_prefix, include_dir


def main(argv: list[str] | None = None) -> int:
    """Print the folders asked for, one a line; exit code 1 if the package has no C++ library."""
    parser = argparse.ArgumentParser(
        prog="python -m nnsmc_pin", description=__doc__.split("\n\n")[0].strip("`: ")
    )
    parser.add_argument("--cmake-dir", action="store_true", help="folder of nnsmc_pinConfig.cmake")
    parser.add_argument("--prefix", action="store_true", help="a CMAKE_PREFIX_PATH entry")
    parser.add_argument("--include-dir", action="store_true", help="folder of the C++ headers")
    args = parser.parse_args(argv)
    if not (args.cmake_dir or args.prefix or args.include_dir):
        parser.print_help()
        return 0
    if not (cmake_dir() / "nnsmc_pinConfig.cmake").is_file():
        print(
            f"python -m nnsmc_pin: error: no C++ library in {cmake_prefix()}: it ships with the "
            "installed wheel (pip install .), not with a source tree on PYTHONPATH",
            file=sys.stderr,
        )
        return 1
    for wanted, folder in (
        (args.cmake_dir, cmake_dir()),
        (args.prefix, cmake_prefix()),
        (args.include_dir, include_dir()),
    ):
        if wanted:
            print(folder)
    return 0


if __name__ == "__main__":
    sys.exit(main())
