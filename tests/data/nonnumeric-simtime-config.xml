<Parameters SimTime="long" CycleTime="50"/>
