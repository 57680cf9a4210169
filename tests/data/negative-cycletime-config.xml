<Parameters SimTime="5000" CycleTime="-50"/>
