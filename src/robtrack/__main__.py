from robtrack.cli import main

main()
