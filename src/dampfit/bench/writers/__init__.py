"""Writers of recorded data, beside the readers (:mod:`dampfit.bench.readers`): campaign folders in
realistic CSV dialects (:mod:`.campaign`) and CAN logs (:mod:`.canlog`)."""
from dampfit.bench.writers.csvcampaign import (DIALECTS, START, Dialect, register_dialect, test_record,
                                            write_campaign)
from dampfit.bench.writers.canwriter import BENCH_DBC, CanSettings, write_can_log

__all__ = [
                                            "BENCH_DBC",
                                            "DIALECTS",
                                            "START",
                                            "CanSettings",
                                            "Dialect",
                                            "register_dialect",
                                            "test_record",
                                            "write_campaign",
                                            "write_can_log",
]
