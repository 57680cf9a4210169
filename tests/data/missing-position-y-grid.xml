<Grid>
	<Position X="3" Dir="0"/>
</Grid>
