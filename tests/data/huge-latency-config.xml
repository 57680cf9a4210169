<Parameters SimTime="5000" ObstacleLatency="1000000000"/>
