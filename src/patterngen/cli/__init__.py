"""The ``patterngen`` command line: one module per command, the only modules that read files
or print.

    patterngen design SPEC [--method riccati|lmi|state-feedback] [--verify structure|full] [--json]
                      [--save K.json|K.mat|K.npz | --save DIR/NAME.c [--c-type double|float]
                       [--generator linear|hopf --amplitude A --mu MU]]
                      (a SPEC with "dt": T > 0 is designed in discrete time)
    patterngen design SPEC --baseline regulator|separation [--json] [--save FILE]
    patterngen cost SPEC --controller K.json|K.mat|K.npz [--json]
    patterngen simulate SPEC [--controller FILE] --impulse T:W1,W2,... [--impulse ...]
                        --t-end T [--dt DT] --out DIR
    patterngen check SPEC
    patterngen demo [cart-pendulum | double-integrator] [--out DIR]
    patterngen demo formation [--agents N] [--out DIR]
    patterngen sweep SPEC --set PATH=GRID [--set ...] [--workers K | --scheduler ADDR]
                     --out DIR [--json]

A SPEC is a JSON, TOML or MATLAB ``.mat`` file (keys: :mod:`patterngen.io.spec`); saved
designs and controllers are JSON, ``.mat`` or ``.npz`` (:mod:`patterngen.io.exchange`).
Every error is one line ``error: ...`` on stderr and exit status 2, never a traceback
(set ``PATTERNGEN_DEBUG=1`` to see one).

Modules: :mod:`.main` (the parser and the error handling), one per command —
:mod:`.design`, :mod:`.cost`, :mod:`.check`, :mod:`.simulate`, :mod:`.sweep`, :mod:`.demo`
— and what they share: :mod:`.files` (reading specs and controllers), :mod:`.output`
(atomic writes, the usage error) and :mod:`.export` (the options of ``--save NAME.c``).
Imports flow from :mod:`.main` to the commands to the shared modules, never back.
"""

from .design import result_to_json
from .files import load_spec, read_controller
from .main import build_parser, main

__all__ = ["build_parser", "load_spec", "main", "read_controller", "result_to_json"]
