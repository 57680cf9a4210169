<Lab Name="bad row" Width="28" Height="14">
	<Row Pos="13" Pattern="  |  |  "/>
</Lab>
