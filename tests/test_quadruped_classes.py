"""Every gait class of the default ``quadruped_swing`` atlas (J = inf,
docs/models.md S7 Decisions 4, 13, 16), pinned on one stored gait: its
footfall order from the stride's start (the flight apex; LH's touch-down for
the walks), legs landing within 1e-4 of the stride of each other sharing a
beat.

The states are points of the session-13 default exploration (``gaitatlas
explore quadruped_swing``; the walks of session 14's; regression pins of
this code). Checked here
independently of the explorer: each is periodic on the event-driven map to
1e-10, and the model's rules (``classify``, Hildebrand's conventions) name it
the class it was stored with.
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import footfall_beats
from gaitatlas.gaits import Gait, PoincareMap
from gaitatlas.models import get_model

MODEL = get_model("quadruped_swing")

#: (class, pattern, section state, footfall order) — one stored gait per class
STORED = [
    ("bounding in place", "bounding",
     {"xd": -1.0510278275092988, "y": 0.7691893283135564, "alpha_LH": -0.4192382925695714, "alphad_LH": -1.7883124785735105, "alpha_RH": -0.4192382925693213, "alphad_RH": -1.7883124785739148, "alpha_LF": 0.4192382926248663, "alphad_LF": -1.7883124785339355, "alpha_RF": 0.41923829262414136, "alphad_RF": -1.7883124785348419},
     [('LH', 'RH'), ('LF', 'RF')]),
    ("bounding with extended suspension", "pronking",
     {"xd": 0.013308189282131904, "y": 1.5390682660954, "alpha_LH": -0.86171608940441, "alphad_LH": 0.7572962787014237, "alpha_RH": -0.8617160894051702, "alphad_RH": 0.757296278754557, "alpha_LF": 0.001630073829060629, "alphad_LF": 0.014500811005706537, "alpha_RF": 0.0016300738290606126, "alphad_RF": 0.014500811005706535},
     [('LF', 'RF'), ('LH', 'RH')]),
    ("bounding with gathered suspension", "pronking",
     {"xd": -0.21180990127401536, "y": 1.5080126349193566, "alpha_LH": -0.004023855899144816, "alphad_LH": -0.21884072646076538, "alpha_RH": -0.0040238558991448296, "alphad_RH": -0.21884072646076547, "alpha_LF": 0.8598776044044747, "alphad_LF": -0.5396773760063637, "alpha_RF": 0.8598776044179808, "alphad_RF": -0.5396773760914956},
     [('LH', 'RH'), ('LF', 'RF')]),
    ("bounding with two suspensions", "bounding",
     {"xd": 0.35898726892504584, "y": 1.5010699794664273, "alpha_LH": -0.001464020288309115, "alphad_LH": 0.3644327713144077, "alpha_RH": -0.0014640202721698473, "alphad_RH": 0.3644327712987967, "alpha_LF": 0.0014640202628846077, "alphad_LF": 0.3644327713126924, "alpha_RF": 0.0014640202595309992, "alphad_RF": 0.36443277131068075},
     [('LH', 'RH'), ('LF', 'RF')]),
    ("half-bound with extended suspension", "pronking",
     {"xd": 0.019944151146733594, "y": 1.4719590904684068, "alpha_LH": -0.003993244068922618, "alphad_LH": 0.015990733980472085, "alpha_RH": 0.7420498765928424, "alphad_RH": 0.004853278049560262, "alpha_LF": -0.003993244068922544, "alphad_LF": 0.01599073398047218, "alpha_RF": -0.003993244068922619, "alphad_RF": 0.015990733980472085},
     [('LF', 'LH', 'RF'), ('RH',)]),
    ("half-bound with gathered suspension", "pronking",
     {"xd": 0.11728814405983279, "y": 1.6105793266605244, "alpha_LH": 0.0867381828773054, "alphad_LH": 0.14560633981782545, "alpha_RH": 0.08673818287724937, "alphad_RH": 0.1456063398178248, "alpha_LF": -0.5710483908339009, "alphad_LF": 0.141118891746096, "alpha_RF": 0.8208208698859825, "alphad_RF": -0.9313758517413074},
     [('LH', 'RH'), ('LF',), ('RF',)]),
    ("pace", "pacing",
     {"xd": -1.156954218593227, "y": 1.2475136347907276, "alpha_LH": 0.7259394831583721, "alphad_LH": -0.5143533328451295, "alpha_RH": 0.2610166251346779, "alphad_RH": -0.9921082637419408, "alpha_LF": 0.7259394831577537, "alphad_LF": -0.5143533328435742, "alpha_RF": 0.2610166251349173, "alphad_RF": -0.9921082637401974},
     [('LF', 'LH'), ('RF', 'RH')]),
    ("pacing in place", "pacing",
     {"xd": 0.0, "y": 2.429491525423729, "alpha_LH": 0.0, "alphad_LH": 0.0, "alpha_RH": 0.0, "alphad_RH": 0.0, "alpha_LF": 0.0, "alphad_LF": 0.0, "alpha_RF": 0.0, "alphad_RF": 0.0},
     [('LF', 'LH'), ('RF', 'RH')]),
    ("pronking", "pronking",
     {"xd": 0.3525754781779117, "y": 1.6121317103853032, "alpha_LH": -3.706562468680172e-12, "alphad_LH": 0.32102895488702893, "alpha_RH": -3.695545436598753e-12, "alphad_RH": 0.32102895488703465, "alpha_LF": -1.0349067430753922e-11, "alphad_LF": 0.32102895488422256, "alpha_RF": -1.035189286214316e-11, "alphad_RF": 0.32102895488422123},
     [('LF', 'LH', 'RF', 'RH')]),
    ("pronking in place", "pronking",
     {"xd": 0.0, "y": 1.456271186440678, "alpha_LH": 0.0, "alphad_LH": 0.0, "alpha_RH": 0.0, "alphad_RH": 0.0, "alpha_LF": 0.0, "alphad_LF": 0.0, "alpha_RF": 0.0, "alphad_RF": 0.0},
     [('LF', 'LH', 'RF', 'RH')]),
    ("rotary gallop", "pronking",
     {"xd": 0.03284896269696933, "y": 1.6166675910789818, "alpha_LH": -0.8390577546365426, "alphad_LH": 0.807249953196244, "alpha_RH": -0.568332142302016, "alphad_RH": 0.0991601760264598, "alpha_LF": 0.3919776620185264, "alphad_LF": 0.08290524162491059, "alpha_RF": 0.8777402167490136, "alphad_RF": -1.1843902783432556},
     [('LF',), ('RH',), ('LH',), ('RF',)]),
    ("running walk, diagonal sequence", "pacing",
     {"xd": 1.0771123405267282, "y": 0.920262508563003, "alpha_LH": 0.5157477533678155, "alphad_LH": 0.808601483492648, "alpha_RH": -0.4184115406653471, "alphad_RH": -0.9506316324485014, "alpha_LF": 0.4184115406799059, "alphad_LF": -0.9506316324324922, "alpha_RF": -0.515747753376705, "alphad_RF": 0.8086014834760828},
     [('LF',), ('LH',), ('RF',), ('RH',)]),
    ("running walk, lateral sequence", "trotting",
     {"xd": 1.0771123405267282, "y": 0.920262508563003, "alpha_LH": 0.5157477533678155, "alphad_LH": 0.808601483492648, "alpha_RH": -0.4184115406653471, "alphad_RH": -0.9506316324485014, "alpha_LF": -0.515747753376705, "alphad_LF": 0.8086014834760828, "alpha_RF": 0.4184115406799059, "alphad_RF": -0.9506316324324922},
     [('RF',), ('LH',), ('LF',), ('RH',)]),
    ("transverse gallop", "pronking",
     {"xd": -0.027899958252016882, "y": 1.6181251244195154, "alpha_LH": -0.8754082606806697, "alphad_LH": 1.1593873568488324, "alpha_RH": -0.4035129157830537, "alphad_RH": -0.07149963629238067, "alpha_LF": 0.8427617247466066, "alphad_LF": -0.8383187621700854, "alpha_RF": 0.5539718086246903, "alphad_RF": -0.0830839500948457},
     [('RH',), ('RF',), ('LF',), ('LH',)]),
    ("trot", "trotting",
     {"xd": -1.156954218593227, "y": 1.2475136347907276, "alpha_LH": 0.7259394831583721, "alphad_LH": -0.5143533328451295, "alpha_RH": 0.2610166251346779, "alphad_RH": -0.9921082637419408, "alpha_LF": 0.2610166251349173, "alphad_LF": -0.9921082637401974, "alpha_RF": 0.7259394831577537, "alphad_RF": -0.5143533328435742},
     [('LH', 'RF'), ('LF', 'RH')]),
    ("trotting in place", "trotting",
     {"xd": 0.0, "y": 2.429491525423729, "alpha_LH": 0.0, "alphad_LH": 0.0, "alpha_RH": 0.0, "alphad_RH": 0.0, "alpha_LF": 0.0, "alphad_LF": 0.0, "alpha_RF": 0.0, "alphad_RF": 0.0},
     [('LH', 'RF'), ('LF', 'RH')]),
    ("walk, diagonal sequence", "touchdown-RH-LF",
     {"xd": 0.18999419170368237, "yd": -0.05489252752641473, "alpha_LH": 0.316859314337507, "alpha_RH": -0.1443343437171057, "alpha_LF": 0.03972766972543128, "alpha_RF": -0.15160495767208088, "alphad_RF": 0.6844665962291037},
     [('LH',), ('RF',), ('RH',), ('LF',)]),
    ("walk, lateral sequence", "touchdown-RH-RF",
     {"xd": 0.18999419170368237, "yd": -0.05489252752641473, "alpha_LH": 0.316859314337507, "alpha_RH": -0.1443343437171057, "alpha_LF": -0.15160495767208088, "alphad_LF": 0.6844665962291037, "alpha_RF": 0.03972766972543128},
     [('LH',), ('LF',), ('RH',), ('RF',)]),
]


def test_every_class_of_the_default_atlas_is_pinned():
    """The default atlas's classes (S7 Decisions 13, 16): all of Hildebrand's
    classes of the model's rules but the half-bound with two suspensions,
    the walks on LH's touch-down section."""
    names = {c for c, *_ in STORED}
    assert names == set(MODEL.gait_classes) - {"half-bound with two suspensions"}


@pytest.mark.parametrize("cls, pattern, state, order", STORED, ids=[s[0] for s in STORED])
def test_a_stored_gait_of_each_class_keeps_its_footfall_order(cls, pattern, state, order):
    pm = PoincareMap(MODEL, pattern, {})
    z = pm.vector(state)
    r = pm(z)
    assert r.outcome.ok and np.max(np.abs(r.z - z)) < 1e-10
    m = Gait(MODEL, pm.params, pattern, z).metrics()
    assert MODEL.classify(pattern, m, pm.as_dict(z)) == cls
    assert footfall_beats(m) == [tuple(b) for b in order]
