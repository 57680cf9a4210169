<Parameters SimTime="0" CycleTime="50" CompassNoise="2.0" BeaconNoise="2.0" ObstacleNoise="0.1" MotorsNoise="1.5"
	BeaconSensor="On" CompassSensor="On"/>
