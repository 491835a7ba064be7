"""OCtx for the scikit-learn recognizers: lookups from a classifier bank per inner fold.

The objective and the search are :func:`ctxnet.criteria.search_binding`'s (mean SqCov
over ``inner_folds`` stratified folds of the *training part only*: the outer test fold is
never seen). What this module adds is the lookup of each inner fold: a
:class:`ClassifierBank` fits one classifier per distinct class set on the inner training
part and predicts the inner test objects once, so every candidate binding is scored
without fitting again.
"""

from __future__ import annotations

from ctxnet.criteria import BindingChoice, inner_draws, search_binding
from ctxnet.data import kfold_splits
from ctxnet.recognizers.bank import ClassifierBank, PrefixCache, array_key


def choose_binding(structure, base_estimator, X, y, *, inner_folds=3, n_repeats=20,
                   random_state=0, max_exhaustive=5000, search_params=None,
                   pipeline_params=None, prefix_cache=None, reuse=True,
                   groups=None) -> BindingChoice:
    """The binding maximising inner-CV SqCov (see the module docstring).

    ``reuse=False`` refits every box classifier for every binding: the slow reference the
    protocol benchmark compares with; both give the same binding and score. ``groups``
    (the windows' repetitions) makes the inner folds repetition-wise.
    """
    pipeline_params = dict(pipeline_params or {})
    cache = prefix_cache if prefix_cache is not None else PrefixCache()
    banks, lookups, y_val = [], [], []
    for train, test in kfold_splits(y, inner_folds, random_state,
                                    "OCtx inner cross-validation", groups):
        bank = ClassifierBank(base_estimator, X[train], y[train],
                              prefix_cache=cache if reuse else None, memoise=reuse,
                              **pipeline_params)
        X_test = X[test]
        key = array_key(X_test)

        def lookup(class_set, bank=bank, X_test=X_test, key=key):
            return bank.predict(class_set, X_test, key)

        banks.append(bank)
        lookups.append(lookup)
        y_val.append(y[test])
    draws = inner_draws(structure, n_repeats, random_state, len(lookups))
    choice = search_binding(structure, lookups, y_val, draws, max_exhaustive=max_exhaustive,
                            search_params=search_params, seed=random_state)
    choice.n_fits = sum(bank.n_fits for bank in banks)
    return choice
