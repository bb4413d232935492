"""Case files: typed and validated settings, built-in cases, ``--set`` overrides."""
from .load import DEFAULT_CASE, builtin_names, case_toml, load_case
from .schema import Case, Material
from .settings import CaseError

__all__ = ["Case", "CaseError", "DEFAULT_CASE", "Material", "builtin_names", "case_toml", "load_case"]
