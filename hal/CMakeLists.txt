# psvf::hal — device interfaces and backends.
