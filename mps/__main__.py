from mps.cli import main

raise SystemExit(main())
