"""Studies composed of whole walks: sweeps over any :class:`controller.walk.WalkConfig` field, on local
processes or a Dask cluster, with Parquet results; the push-recovery protocol.

Modules: ``fields`` (dotted config paths), ``spec`` (TOML / CLI sweep specs), ``cases`` and ``isolate``
(one case, in its own process), ``engines`` (process pool or Dask), ``runner`` (the driver: retries,
bisection, resume), ``results`` (Parquet), ``report`` and ``plots``, ``push`` (the push protocol), ``cli``.
Only the public walking API is used: ``WalkConfig``, ``run_walk``, ``summarize``, ``save_outputs``.
"""
