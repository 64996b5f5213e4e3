import math

import pytest

from actuator_ros_utils.param_spec import ParamSpec, check_value, help_text

GAIN = ParamSpec('kp', 1.0, 'proportional gain', unit='rad/rad', min_value=0.0, max_value=100.0)
MODE = ParamSpec('mode', 'operator', 'controller kind', choices=('operator', 'pi'))
COUNT = ParamSpec('depth', 10, 'queue depth', min_value=1)
FLAG = ParamSpec('enabled', True, 'on or off')


@pytest.mark.parametrize('spec, value', [
    (GAIN, 0.0), (GAIN, 100.0), (GAIN, 5), (MODE, 'pi'), (COUNT, 1), (FLAG, False)])
def test_accepts_valid_values(spec, value):
    assert check_value(spec, value) is None


@pytest.mark.parametrize('spec, value, words', [
    (GAIN, -0.1, '>= 0'), (GAIN, 100.5, '<= 100'), (GAIN, math.nan, 'finite'),
    (GAIN, math.inf, 'finite'), (GAIN, 'a', 'number'), (GAIN, True, 'number'),
    (MODE, 'pid', 'one of operator, pi'), (MODE, 3, 'string'),
    (COUNT, 0, '>= 1'), (COUNT, 1.5, 'integer'), (FLAG, 1, 'bool')])
def test_rejects_with_reason_naming_value(spec, value, words):
    reason = check_value(spec, value)
    assert reason is not None and words in reason and spec.name in reason


def test_invalid_default_is_refused_at_definition():
    with pytest.raises(ValueError, match='kp'):
        ParamSpec('kp', -1.0, 'gain', min_value=0.0)


def test_help_lists_every_parameter_with_range():
    text = help_text('controller', 'Runs it.', [GAIN, MODE])
    assert 'kp (default 1.0 [0, 100])' in text and 'one of operator, pi' in text
