"""The globals a peer library's pickled state may name: the allow-lists of
:func:`adaptix.adapters.common.unpack` (issue 22, section 3).

A pickle names every class and function it needs as ``module:name`` and the
unpickler imports and calls them: a state naming ``os:system`` runs a shell
command. The restricted unpickler admits only the names below, per library,
and refuses anything else before importing it.

Measured, not guessed: every global the states of pycma 4, optuna 4 (TPE
sampler) and nevergrad 1.0 name, recorded by an unpickler that lists what it is
asked for, over 30 blocks of ``cma`` and ``bo`` and 12 blocks of each of the
401 optimisers of ``nevergrad.optimizers.registry`` whose state pickles
(with numpy 2, scipy and scikit-learn as installed with ``adaptix[peers]``).
The numpy reconstructors are listed under both their numpy 2 (``numpy._core``)
and numpy 1 (``numpy.core``) modules, so a state written with either loads.

Every entry is a class or a pure function of the library or of the numpy,
scipy, scikit-learn or standard-library objects it keeps; none writes a file
or starts a process when called. ``builtins:getattr`` (how a pickle rebuilds
a bound method) is never admitted as such: :data:`ATTRIBUTES` lists the
exact ``(class, attribute)`` pairs a state may look up.

A state a later library version writes may name a global not listed here; it
is refused with the name, and an entry added here once checked (run the
peer's resume test, tests/core/test_peers.py, with the new version).
"""

from __future__ import annotations

#: numpy arrays, scalars, dtypes and random generators: every library's states hold them.
NUMPY = frozenset(
    {
        "numpy:dtype",
        "numpy:ndarray",
        "numpy._core.multiarray:_reconstruct",
        "numpy._core.multiarray:scalar",
        "numpy._core.numeric:_frombuffer",
        "numpy.linalg:eigh",
        "numpy.random._mt19937:MT19937",
        "numpy.random._pcg64:PCG64",
        "numpy.random._pickle:__bit_generator_ctor",
        "numpy.random._pickle:__generator_ctor",
        "numpy.random._pickle:__randomstate_ctor",
        "numpy.random.bit_generator:SeedSequence",
        "numpy.random.bit_generator:__pyx_unpickle_SeedSequence",
        "numpy.core.multiarray:_reconstruct",
        "numpy.core.multiarray:scalar",
        "numpy.core.numeric:_frombuffer",
    }
)

#: pycma's CMAEvolutionStrategy, with the cma adapter's seeded sampler.
CMA = NUMPY | frozenset(
    {
        "adaptix.adapters.cma_es:_Randn",
        "cma.boundary_handler:BoundNone",
        "cma.boundary_handler:BoundTransform",
        "cma.evolution_strategy:CMAEvolutionStrategy",
        "cma.evolution_strategy:_CMASolutionDict_empty",
        "cma.evolution_strategy:_CMASolutionDict_functional",
        "cma.evolution_strategy:_CMAStopDict",
        "cma.evolution_strategy:_StopTolXStagnation",
        "cma.evolution_strategy:_cc_from_c1",
        "cma.evolution_strategy:_pass",
        "cma.logger:CMADataLogger",
        "cma.optimization_tools:BestSolution",
        "cma.options_parameters:CMAOptions",
        "cma.options_parameters:CMAParameters",
        "cma.options_parameters:is_feasible",
        "cma.recombination_weights:RecombinationWeights",
        "cma.sampler:GaussFullSampler",
        "cma.sampler:GaussStandardConstant",
        "cma.sigma_adaptation:CMAAdaptSigmaCSA",
        "cma.transformations:BoxConstraintsLinQuadTransformation",
        "cma.transformations:DiagonalDecoding",
        "cma.transformations:GenoPheno",
        "cma.transformations:RoundIntegerVariables",
        "cma.utilities.utils:BlancClass",
        "cma.utilities.utils:DictFromTagsInString",
        "cma.utilities.utils:ElapsedWCTime",
        "cma.utilities.utils:MoreToWrite",
        "cma.utilities.utils:SolutionDict",
    }
)

#: optuna's Study with its in-memory storage and TPE sampler (the bo adapter's default).
OPTUNA = NUMPY | frozenset(
    {
        "datetime:datetime",
        "optuna.distributions:FloatDistribution",
        "optuna.pruners._median:MedianPruner",
        "optuna.samplers._lazy_random_state:LazyRandomState",
        "optuna.samplers._random:RandomSampler",
        "optuna.samplers._tpe.parzen_estimator:_ParzenEstimator",
        "optuna.samplers._tpe.parzen_estimator:_ParzenEstimatorParameters",
        "optuna.samplers._tpe.sampler:TPESampler",
        "optuna.samplers._tpe.sampler:default_gamma",
        "optuna.samplers._tpe.sampler:default_weights",
        "optuna.search_space.intersection:IntersectionSearchSpace",
        "optuna.storages._in_memory:InMemoryStorage",
        "optuna.storages._in_memory:_StudyInfo",
        "optuna.study._study_direction:StudyDirection",
        "optuna.study.study:Study",
        "optuna.trial._frozen:FrozenTrial",
        "optuna.trial._state:TrialState",
        "optuna.trial._trial:Trial",
    }
)

#: nevergrad's optimisers, their parametrization, and the libraries some of them keep (pycma, scipy.stats,
#: scikit-learn, bayes_opt); ``builtins:getattr`` only for :data:`ATTRIBUTES`.
NEVERGRAD = CMA | frozenset(
    {
        "builtins:getattr",
        "builtins:range",
        "bayes_opt.bayesian_optimization:BayesianOptimization",
        "bayes_opt.bayesian_optimization:Queue",
        "bayes_opt.target_space:TargetSpace",
        "collections:OrderedDict",
        "collections:deque",
        "nevergrad.common.tools:OrderedSet",
        "nevergrad.optimization.differentialevolution:DifferentialEvolution",
        "nevergrad.optimization.differentialevolution:_DE",
        "nevergrad.optimization.es:EvolutionStrategy",
        "nevergrad.optimization.es:_EvolutionStrategy",
        "nevergrad.optimization.multiobjective.nsga2:rank",
        "nevergrad.optimization.oneshot:RandomSearchMaker",
        "nevergrad.optimization.oneshot:SamplingSearch",
        "nevergrad.optimization.oneshot:_RandomSearch",
        "nevergrad.optimization.oneshot:_SamplingSearch",
        "nevergrad.optimization.optimizerlib:BFGSCMA",
        "nevergrad.optimization.optimizerlib:BFGSCMAPlus",
        "nevergrad.optimization.optimizerlib:CM",
        "nevergrad.optimization.optimizerlib:CMA",
        "nevergrad.optimization.optimizerlib:CMandAS2",
        "nevergrad.optimization.optimizerlib:Carola3",
        "nevergrad.optimization.optimizerlib:Chaining",
        "nevergrad.optimization.optimizerlib:ChoiceBase",
        "nevergrad.optimization.optimizerlib:ConfPSO",
        "nevergrad.optimization.optimizerlib:ConfPortfolio",
        "nevergrad.optimization.optimizerlib:ConfSplitOptimizer",
        "nevergrad.optimization.optimizerlib:EDA",
        "nevergrad.optimization.optimizerlib:EMNA",
        "nevergrad.optimization.optimizerlib:F2SQPCMA",
        "nevergrad.optimization.optimizerlib:F3SQPCMA",
        "nevergrad.optimization.optimizerlib:FSQPCMA",
        "nevergrad.optimization.optimizerlib:ForceMultiCobyla",
        "nevergrad.optimization.optimizerlib:LogBFGSCMA",
        "nevergrad.optimization.optimizerlib:LogBFGSCMAPlus",
        "nevergrad.optimization.optimizerlib:LogMultiBFGS",
        "nevergrad.optimization.optimizerlib:LogMultiBFGSPlus",
        "nevergrad.optimization.optimizerlib:LogSQPCMA",
        "nevergrad.optimization.optimizerlib:LogSQPCMAPlus",
        "nevergrad.optimization.optimizerlib:MetaCMA",
        "nevergrad.optimization.optimizerlib:MultiBFGS",
        "nevergrad.optimization.optimizerlib:MultiBFGSPlus",
        "nevergrad.optimization.optimizerlib:MultiCobyla",
        "nevergrad.optimization.optimizerlib:MultiCobylaPlus",
        "nevergrad.optimization.optimizerlib:MultiDiscrete",
        "nevergrad.optimization.optimizerlib:MultiSQP",
        "nevergrad.optimization.optimizerlib:MultiSQPPlus",
        "nevergrad.optimization.optimizerlib:MultipleSingleRuns",
        "nevergrad.optimization.optimizerlib:NGOpt10",
        "nevergrad.optimization.optimizerlib:NGOpt12",
        "nevergrad.optimization.optimizerlib:NGOpt15",
        "nevergrad.optimization.optimizerlib:NGOpt4",
        "nevergrad.optimization.optimizerlib:NGOpt8",
        "nevergrad.optimization.optimizerlib:NGOptF2",
        "nevergrad.optimization.optimizerlib:NgIohRW2",
        "nevergrad.optimization.optimizerlib:NoisyBandit",
        "nevergrad.optimization.optimizerlib:NoisySplit",
        "nevergrad.optimization.optimizerlib:ParametrizedBO",
        "nevergrad.optimization.optimizerlib:ParametrizedCMA",
        "nevergrad.optimization.optimizerlib:ParametrizedMetaModel",
        "nevergrad.optimization.optimizerlib:ParametrizedOnePlusOne",
        "nevergrad.optimization.optimizerlib:ParametrizedTBPSA",
        "nevergrad.optimization.optimizerlib:Portfolio",
        "nevergrad.optimization.optimizerlib:Rescaled",
        "nevergrad.optimization.optimizerlib:SPSA",
        "nevergrad.optimization.optimizerlib:SQPCMA",
        "nevergrad.optimization.optimizerlib:SQPCMAPlus",
        "nevergrad.optimization.optimizerlib:SplitOptimizer",
        "nevergrad.optimization.optimizerlib:SqrtBFGSCMA",
        "nevergrad.optimization.optimizerlib:SqrtBFGSCMAPlus",
        "nevergrad.optimization.optimizerlib:SqrtMultiBFGS",
        "nevergrad.optimization.optimizerlib:SqrtMultiBFGSPlus",
        "nevergrad.optimization.optimizerlib:SqrtSQPCMA",
        "nevergrad.optimization.optimizerlib:SqrtSQPCMAPlus",
        "nevergrad.optimization.optimizerlib:_BO",
        "nevergrad.optimization.optimizerlib:_CMA",
        "nevergrad.optimization.optimizerlib:_Chain",
        "nevergrad.optimization.optimizerlib:_EMNA",
        "nevergrad.optimization.optimizerlib:_FakeFunction",
        "nevergrad.optimization.optimizerlib:_MSR",
        "nevergrad.optimization.optimizerlib:_MetaModel",
        "nevergrad.optimization.optimizerlib:_OnePlusOne",
        "nevergrad.optimization.optimizerlib:_PSO",
        "nevergrad.optimization.optimizerlib:_PopulationSizeController",
        "nevergrad.optimization.optimizerlib:_Rescaled",
        "nevergrad.optimization.optimizerlib:_TBPSA",
        "nevergrad.optimization.optimizerlib:cGA",
        "nevergrad.optimization.sequences:HaltonPermutationGenerator",
        "nevergrad.optimization.sequences:HaltonSampler",
        "nevergrad.optimization.sequences:HammersleySampler",
        "nevergrad.optimization.sequences:LHSSampler",
        "nevergrad.optimization.sequences:RandomSampler",
        "nevergrad.optimization.sequences:Rescaler",
        "nevergrad.optimization.utils:Archive",
        "nevergrad.optimization.utils:ConstraintManager",
        "nevergrad.optimization.utils:MultiValue",
        "nevergrad.optimization.utils:Pruning",
        "nevergrad.optimization.utils:UidQueue",
        "nevergrad.parametrization._datalayers:Bound",
        "nevergrad.parametrization._layering:ArrayCasting",
        "nevergrad.parametrization.container:Dict",
        "nevergrad.parametrization.core:Constant",
        "nevergrad.parametrization.core:Parameter",
        "nevergrad.parametrization.core:default_congruence",
        "nevergrad.parametrization.data:Array",
        "nevergrad.parametrization.helpers:Normalizer",
        "nevergrad.parametrization.transforms:Affine",
        "nevergrad.parametrization.transforms:ArctanBound",
        "nevergrad.parametrization.transforms:Clipping",
        "nevergrad.parametrization.transforms:CumulativeDensity",
        "nevergrad.parametrization.utils:BoundChecker",
        "nevergrad.parametrization.utils:FunctionInfo",
        "nevergrad.parametrization.utils:Subobjects",
        "scipy.stats._continuous_distns:cauchy_gen",
        "scipy.stats._continuous_distns:norm_gen",
        "sklearn.gaussian_process._gpr:GaussianProcessRegressor",
        "sklearn.gaussian_process.kernels:Matern",
    }
)

#: The only attribute look-ups a state may do: bound methods that compute, nothing else.
ATTRIBUTES = frozenset(
    {
        ("numpy.random.mtrand:RandomState", "randn"),
        ("scipy.stats._continuous_distns:norm_gen", "cdf"),
        ("scipy.stats._continuous_distns:norm_gen", "ppf"),
        ("scipy.stats._continuous_distns:cauchy_gen", "cdf"),
        ("scipy.stats._continuous_distns:cauchy_gen", "ppf"),
    }
)

#: The allow-list of each library whose state adapters pickle.
ALLOWED = {"cma": CMA, "optuna": OPTUNA, "nevergrad": NEVERGRAD}
