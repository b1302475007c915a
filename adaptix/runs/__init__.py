"""The run machinery: a run's configuration (:mod:`.config`), resolved into live objects (:mod:`.resolve`,
:mod:`.setup`); the online loop (:mod:`.loop`); one run to its folder (:mod:`.run`, :mod:`.runio`,
:mod:`.runplots`); the run store (:mod:`.store`); executors of work units (:mod:`.execution`); signals
(:mod:`.signals`) and what a run records of its software (:mod:`.provenance`). docs/architecture.md has the map.
"""
