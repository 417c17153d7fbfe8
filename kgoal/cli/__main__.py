from kgoal.cli.app import main

raise SystemExit(main())
