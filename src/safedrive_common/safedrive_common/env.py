# SPDX-License-Identifier: Apache-2.0
"""The middleware environment every safedrive process runs in.

Rules (see the top-level README):
- DDS never leaves this machine: ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST unless the user
  chose another range explicitly;
- the shipped Fast DDS profile (large shared-memory segment, every socket on 127.0.0.1,
  discovery by unicast to 127.0.0.1) is used unless the user points
  FASTRTPS_DEFAULT_PROFILES_FILE elsewhere. With the shipped profile, LOCALHOST is run as
  SYSTEM_DEFAULT: the profile already does what LOCALHOST means, and rmw_fastrtps's
  LOCALHOST mode adds a UDP transport of its own whose sockets bind every interface
  (see fastdds.xml);
- tools that start several processes (launcher, tests, make) give the run its own
  ROS_DOMAIN_ID unless the user set one, so parallel runs do not cross-talk.
"""
import os
from pathlib import Path
import random

FASTDDS_PROFILE = Path(__file__).resolve().parent / 'fastdds.xml'


def middleware_defaults():
    """The variables every node needs, as a dict (does not pick a domain id)."""
    return {
        'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
        'FASTRTPS_DEFAULT_PROFILES_FILE': str(FASTDDS_PROFILE),
        'RMW_IMPLEMENTATION': 'rmw_fastrtps_cpp',
    }


def configure_process_environment(environ=None):
    """Fill in the middleware defaults in `environ` (os.environ) without overriding."""
    environ = os.environ if environ is None else environ
    for key, value in middleware_defaults().items():
        environ.setdefault(key, value)
    if (environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
            and uses_shipped_profile(environ)):
        environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'SYSTEM_DEFAULT'
    return environ


def uses_shipped_profile(environ):
    """True when FASTRTPS_DEFAULT_PROFILES_FILE names this package's fastdds.xml."""
    path = environ.get('FASTRTPS_DEFAULT_PROFILES_FILE', '')
    try:
        return bool(path) and os.path.samefile(path, FASTDDS_PROFILE)
    except OSError:
        return False


def run_environment(base=None, domain_id=None):
    """Environment for a multi-process run: defaults plus a per-run ROS_DOMAIN_ID."""
    env = dict(os.environ if base is None else base)
    configure_process_environment(env)
    if domain_id is not None:
        env['ROS_DOMAIN_ID'] = str(domain_id)
    elif not env.get('ROS_DOMAIN_ID'):
        env['ROS_DOMAIN_ID'] = str(pick_domain_id())
    return env


def pick_domain_id():
    """A domain id for one run, away from the default 0 (valid Fast DDS ids: 0-232)."""
    return random.SystemRandom().randint(100, 199)
