"""Reading case files and built-in cases, applying ``--set`` overrides."""
from __future__ import annotations

import difflib
import tomllib
from importlib import resources
from pathlib import Path

from .schema import Case
from .settings import CaseError, build, replace_path, to_toml
from .velocity_model import resolve_model_path

#: The case run by a bare ``parmca``: the paper's Lamb problem on the hybrid medium,
#: the line load on the matching line between grid and automata.
DEFAULT_CASE = "lamb-hybrid"


def builtin_names() -> list:
    """Names of the built-in cases, sorted."""
    folder = resources.files(__package__) / "builtin"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def builtin_text(name: str) -> str:
    return (resources.files(__package__) / "builtin" / f"{name}.toml").read_text()


def parse_override(text: str) -> tuple[str, object]:
    """Split ``section.key=value``; the value is read as TOML (``1e3``, ``"hex"``, ``[0, -1]``),
    falling back to a bare string so ``--set mca.packing=hex`` works."""
    if "=" not in text:
        raise CaseError(f"--set {text!r}: expected section.key=value")
    key, raw = text.split("=", 1)
    key = key.strip()
    if not key or "." not in key and key not in ("sources", "receivers", "receiver_lines", "inclusions", "loads"):
        raise CaseError(f"--set {text!r}: name the setting with its section, e.g. time.duration=0.5")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return key, value


def case_folder(name_or_path: str) -> Path:
    """The folder that relative paths in a case (``model.file``) are taken from: the case
    file's, or the built-in cases' for a built-in name."""
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.exists():
        return path.resolve().parent
    return Path(str(resources.files(__package__) / "builtin"))


def read_case_source(name_or_path: str) -> tuple[str, str]:
    """Return (toml text, where it came from) for a built-in name or a file path."""
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.exists():
        if not path.is_file():
            raise CaseError(f"case file {name_or_path!r} does not exist")
        return path.read_text(), str(path)
    names = builtin_names()
    if name_or_path not in names:
        close = difflib.get_close_matches(name_or_path, names, n=1, cutoff=0.4)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        raise CaseError(f"no built-in case named {name_or_path!r}{hint} ('parmca cases' lists them; "
                        f"a case file must end in .toml)")
    return builtin_text(name_or_path), f"built-in case {name_or_path}"


def load_case(name_or_path: str | None = None, overrides=()) -> Case:
    """Read, override and validate a case.

    Parameters
    ----------
    name_or_path : str, optional
        A built-in case name or a path to a TOML file (default: the built-in default case).
    overrides : sequence of str
        ``section.key=value`` strings, applied in order before validation.

    A relative ``model.file`` in the case is taken from the case file's folder, one
    given by an override from the working directory; the case holds it absolute (so a
    restart, or ``parmca show``'s output, finds the same file).

    Raises
    ------
    CaseError
        With one line that names the offending setting and what is allowed.
    """
    text, origin = read_case_source(name_or_path or DEFAULT_CASE)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(f"{origin}: not valid TOML: {exc}") from None
    resolve_model_path(data, case_folder(name_or_path or DEFAULT_CASE))
    for item in overrides:
        key, value = parse_override(item)
        replace_path(data, key, value)
    resolve_model_path(data, Path.cwd())
    return build(Case, data)


def case_toml(case: Case) -> str:
    """The complete case (all defaults filled in) as TOML that ``parmca run`` accepts."""
    return ("# parmca case; units are SI (m, s, kg, Pa; forces per unit thickness N/m).\n"
            "# z is up; the free surface is z = 0 and the medium spans -depth <= z <= 0.\n\n"
            + to_toml(case))
