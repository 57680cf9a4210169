<Grid>
	<Position X="3" Y="11" Dir="0"/>
</Grid>
