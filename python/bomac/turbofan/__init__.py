"""The paper's turbofan study, a floor above the library: the linear model (47)
and its numbers (``model``, ``units``, ``paper``), the standard atmosphere
(``atmosphere``), the nonlinear engine and its limit protection (``engine``,
``protection``), the LMI and μ baselines of section IV (``baselines``), the
cases and missions (``presets``) and the engine's figures (``figures``).

``bomac.presets`` and ``bomac.engine`` are these ``presets`` and ``engine``.
"""
