"""dampfit fitting: identification with lmfit, diagnosis, reports and the ``dampfit`` CLI."""
