"""Independent references for farsight_eval's metrics (JSON on stdin, JSON on stdout).

Request: {"classification": [{"scores": [...], "truth": [bool...], "pred": [bool...]}, ...],
          "mhd": [{"a": [[x, y], ...], "b": [[x, y], ...]}, ...]}
Reply:   {"classification": [{"roc_auc", "average_precision", "precision", "recall", "f1"}, ...],
          "mhd": [float, ...]}

scikit-learn's roc_auc_score, average_precision_score and precision/recall/f1_score (zero_division=0); a metric
scikit-learn refuses (one class for AUROC) or warns about (no positive for AP) is null. The Modified Hausdorff
Distance (Dubuisson & Jain) by brute force over all pairs with NumPy.
"""

import json
import sys
import warnings

import numpy as np


def classification(case):
    # Imported here: scikit-learn takes seconds to load, and the MHD requests need only NumPy.
    from sklearn.metrics import average_precision_score, f1_score, precision_score, recall_score, roc_auc_score

    truth = np.asarray(case["truth"], bool)
    scores = np.asarray(case["scores"], float)
    pred = np.asarray(case["pred"], bool)
    both = len(np.unique(truth)) == 2
    return {
        "roc_auc": float(roc_auc_score(truth, scores)) if both else None,
        "average_precision": float(average_precision_score(truth, scores)) if truth.any() else None,
        "precision": float(precision_score(truth, pred, zero_division=0)),
        "recall": float(recall_score(truth, pred, zero_division=0)),
        "f1": float(f1_score(truth, pred, zero_division=0)),
    }


def mhd(case):
    a = np.asarray(case["a"], float)
    b = np.asarray(case["b"], float)
    d = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2)
    return float(max(d.min(axis=1).mean(), d.min(axis=0).mean()))


if __name__ == "__main__":
    # Single-class prediction arrays make scikit-learn warn on stderr; the values are what is compared.
    warnings.simplefilter("ignore")
    req = json.load(sys.stdin)
    print(
        json.dumps(
            {
                "classification": [classification(c) for c in req.get("classification", [])],
                "mhd": [mhd(c) for c in req.get("mhd", [])],
            }
        )
    )
