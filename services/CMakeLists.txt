# Each service: <name>_core (plain C++, no DDS), DDS adapters, a thin main.
