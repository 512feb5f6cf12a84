"""Stage 1: the machine description: its data model, and loading + checking YAML."""

from fieldc.machine.model import Arm, Clustering, FieldsSpec, Joint, Link, Machine, Scanner, Switching

__all__ = [
    "Arm",
    "Clustering",
    "FieldsSpec",
    "Joint",
    "Link",
    "Machine",
    "Scanner",
    "Switching",
]
