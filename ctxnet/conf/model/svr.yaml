# Classical context recognizer (ctxnet.recognizers.ContextRecognizer) over the paper's
# base classifier 'svr' (conf/classifier/svr.yaml), the same pipeline as in evaluate.py.
_target_: ctxnet.recognizers.ContextRecognizer
base_estimator: svr
