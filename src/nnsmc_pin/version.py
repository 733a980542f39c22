"""The package's version, in one place below every layer (``pyproject.toml`` repeats it)."""

__version__ = "0.1.0"


def code_fingerprint() -> str:
    """A digest of the installed package's code: its Python files, data files and compiled modules.

    The version string changes at releases only; this changes with any edit or rebuild, so a
    result saved by one build can be told from another's (a resumed sweep recomputes those).
    Computed once per process (about 0.15-0.3 s: 6 MB, mostly the compiled modules).
    """
    global _FINGERPRINT
    if _FINGERPRINT is None:
        import hashlib
        from pathlib import Path

        package = Path(__file__).resolve().parent
        digest = hashlib.sha256(__version__.encode())
        for path in sorted(package.rglob("*")):
            if path.suffix in (".py", ".toml", ".so") and "__pycache__" not in path.parts:
                digest.update(str(path.relative_to(package)).encode())
                digest.update(path.read_bytes())
        _FINGERPRINT = f"{__version__}+{digest.hexdigest()[:16]}"
    return _FINGERPRINT


_FINGERPRINT: str | None = None
