"""dampfit bench: test planning (EN 13802 cycles), the virtual bench, log ingestion and
conditioning into a Campaign.  Imports ``models`` (the virtual bench simulates), never
``fitting``."""
