"""``python -m rwd_env.deploy``."""

from rwd_env.deploy.cli import main

raise SystemExit(main())
