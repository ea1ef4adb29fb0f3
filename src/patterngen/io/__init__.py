"""Files in and out: design specs (JSON, TOML, .mat), named patterns, the exchange
formats of designs and controllers (.json, .mat, .npz); bytes and mappings in and out —
reading and writing files is the command line's job (:mod:`patterngen.cli`)."""
