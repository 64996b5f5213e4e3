"""The `main()` every node of the project shares (Jazzy pattern, clean stops)."""

import sys

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException

from .parameters import exit_if_help


def run_node(node_factory, program: str, summary: str, specs, args=None) -> int:
    """Answer --help, start rclpy, spin `node_factory()`, stop cleanly; exit code.

    A node that refuses its start-up parameters (ValueError, OSError,
    ParameterException from the factory) exits 2 with the reason on stderr.
    SIGINT/SIGTERM end with 0: on SIGTERM rclpy sometimes raises RCLError
    ("context is not valid") from the wait set instead of
    ExternalShutdownException; that is a normal stop once rclpy is shut down.
    """
    exit_if_help(sys.argv if args is None else args, program, summary, specs)
    rclpy.init(args=args)
    node = None
    try:
        node = node_factory()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ValueError, OSError, ParameterException) as exc:
        if node is None:
            print(f'{program}: {exc}', file=sys.stderr)
            return 2
        raise
    except Exception:
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
