"""The compiled side of robtrack: everything that turns the registries' statements into the
fixed-step kernel that runs, behind one interface.

- The state and scratch ABI and its packing: :mod:`~robtrack.compiled.abi` (segments and
  offsets), :mod:`~robtrack.compiled.layout` (the offsets the laws read),
  :mod:`~robtrack.compiled.state_layout`, :mod:`~robtrack.compiled.packing`.
- The numba backend: :mod:`~robtrack.compiled.kernel` (RK4 and the divergence checks),
  :mod:`~robtrack.compiled.closed_loop` (plant + observer + law, one derivative),
  :mod:`~robtrack.compiled.dynamics` (M, C, G, F, the regressor), :mod:`~robtrack.compiled._jit`
  (the numba decorator and its cache), :mod:`~robtrack.compiled._numba_compat`.
- Generated source, a build output never committed: :mod:`~robtrack.compiled.codegen` renders the
  dispatches and offsets from the registries, :mod:`~robtrack.compiled._generated` imports them
  (``robtrack.compiled._state``, ``_scratch``, ``_model_dispatch``, ``_observer_dispatch``,
  ``_controller_dispatch``) from the cache.
- The C backend: :mod:`~robtrack.compiled.c_translate` (the numba-subset statements of every
  model, observer and law translated to C, operation for operation),
  :mod:`~robtrack.compiled.c_kernel` (the variant's C unit: ``csrc/`` and the translations),
  :mod:`~robtrack.compiled.c_build` (content-hashed, digest-checked builds),
  :mod:`~robtrack.compiled._ccall`; :mod:`~robtrack.compiled.chain_code` emits a serial chain's
  dynamics.

What the rest of robtrack calls: :func:`robtrack.simulation.simulate` picks the backend
(``c_kernel.load`` / ``kernel``), the laws and models write their numba statements against
:mod:`~robtrack.compiled.layout` and :mod:`~robtrack.compiled._jit`. Importing this package
imports nothing heavy.
"""
