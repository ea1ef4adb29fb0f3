"""Files in and out: design specs (JSON, TOML, .mat, :mod:`.spec`), named patterns
(:mod:`.patterns`), the exchange formats of designs and controllers (.json, .mat, .npz,
:mod:`.exchange`) and the C export of a sampled-data controller (:mod:`.ccode`). Bytes,
mappings and files in, bytes and files out; nothing here imports the command line, and
this package imports none of its modules eagerly (the spec readers sit below the design
routes, the C export above them)."""
