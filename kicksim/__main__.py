from kicksim.cli import main

raise SystemExit(main())
