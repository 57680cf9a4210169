<Parameters SimTime="5000" ObstacleNoise="nan"/>
