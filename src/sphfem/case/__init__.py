from .load import CaseError, load_case
from .schema import Case

__all__ = ["Case", "CaseError", "load_case"]
