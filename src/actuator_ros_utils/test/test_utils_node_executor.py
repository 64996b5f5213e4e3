"""run_node's executor choice and OpenCV thread count (pure parts; the processes are in
test_utils_node_main.py)."""

import sys
import types

import pytest

from actuator_ros_utils import node_main


@pytest.mark.parametrize('environ, choice', [
    ({}, 'events'), ({'ACTUATOR_ROS_EXECUTOR': ''}, 'events'),
    ({'ACTUATOR_ROS_EXECUTOR': 'events'}, 'events'),
    ({'ACTUATOR_ROS_EXECUTOR': 'single'}, 'single'),
])
def test_executor_choice(environ, choice):
    assert node_main.executor_choice(environ) == choice


@pytest.mark.parametrize('value', ['multi', 'Events', ' single'])
def test_an_unknown_executor_names_the_choices(value):
    with pytest.raises(ValueError, match=r"ACTUATOR_ROS_EXECUTOR=.* is not one of: events, "
                                         r"single"):
        node_main.executor_choice({'ACTUATOR_ROS_EXECUTOR': value})


@pytest.mark.process
def test_make_executor(ros_context):
    from rclpy.executors import SingleThreadedExecutor
    context, _executor, _spin = ros_context
    single = node_main.make_executor('single', context)
    events = node_main.make_executor('events', context)
    try:
        assert type(single) is SingleThreadedExecutor
        assert not isinstance(events, SingleThreadedExecutor)  # rclpy's C++ EventsExecutor
        assert type(events).__name__ == 'EventsExecutor'
    finally:
        single.shutdown()
        events.shutdown()


class FakeCv2(types.ModuleType):
    def __init__(self):
        super().__init__('cv2')
        self.threads = []

    def setNumThreads(self, count):  # noqa: N802 - OpenCV's name
        self.threads.append(count)


def test_opencv_runs_on_one_thread_where_it_is_imported(monkeypatch):
    fake = FakeCv2()
    monkeypatch.setitem(sys.modules, 'cv2', fake)
    monkeypatch.delenv('OPENCV_FOR_THREADS_NUM', raising=False)
    assert node_main.one_opencv_thread() is True
    assert fake.threads == [1]


def test_opencv_thread_count_set_by_the_user_is_kept(monkeypatch):
    fake = FakeCv2()
    monkeypatch.setitem(sys.modules, 'cv2', fake)
    monkeypatch.setenv('OPENCV_FOR_THREADS_NUM', '2')
    assert node_main.one_opencv_thread() is False
    assert fake.threads == []


def test_a_process_without_opencv_does_not_import_it(monkeypatch):
    monkeypatch.delitem(sys.modules, 'cv2', raising=False)
    monkeypatch.delenv('OPENCV_FOR_THREADS_NUM', raising=False)
    assert node_main.one_opencv_thread() is False
    assert 'cv2' not in sys.modules
