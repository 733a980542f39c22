"""The commands of the ``nnsmc-pin`` command line, a module per family.

The parser and the entry point are :mod:`nnsmc_pin.cli`'s; the sweep's commands are
:mod:`nnsmc_pin.sweep.cli`'s.
"""
