<Parameters SimTime="5000" MotorsNoise="-1"/>
