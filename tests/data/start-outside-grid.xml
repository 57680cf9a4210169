<Grid>
	<Position X="100" Y="100" Dir="0"/>
</Grid>
