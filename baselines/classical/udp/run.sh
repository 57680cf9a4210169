#!/bin/sh
# Official contract: ./run.sh -c 4 -p <pos> -r <name> -h <host> -f <base>
exec python3 "$(dirname "$0")/client.py" "$@"
