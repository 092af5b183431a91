<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40600">
	<ExternalLoads name="arm26_loads">
		<objects>
			<ExternalForce name="hand">
				<!--Name of the body the force is applied to.-->
				<applied_to_body>r_ulna_radius_hand</applied_to_body>
				<!--Name of the body the force is expressed in (default is ground).-->
				<force_expressed_in_body>r_humerus</force_expressed_in_body>
				<!--Name of the body the point is expressed in (default is ground).-->
				<point_expressed_in_body>ground</point_expressed_in_body>
				<!--Identifier (string) to locate the force to be applied in the data source.-->
				<force_identifier>hand_force_v</force_identifier>
				<!--Identifier (string) to locate the point to be applied in the data source.-->
				<point_identifier>hand_force_p</point_identifier>
				<!--Identifier (string) to locate the torque to be applied in the data source.-->
				<torque_identifier>hand_torque_</torque_identifier>
				<!--Name of the data source (Storage) that will supply the force data.-->
				<data_source_name>arm26_loads.mot</data_source_name>
			</ExternalForce>
			<ExternalForce name="grip">
				<!--Name of the body the force is applied to.-->
				<applied_to_body>r_ulna_radius_hand</applied_to_body>
				<!--Name of the body the force is expressed in (default is ground).-->
				<force_expressed_in_body>ground</force_expressed_in_body>
				<!--Name of the body the point is expressed in (default is ground).-->
				<point_expressed_in_body>r_ulna_radius_hand</point_expressed_in_body>
				<!--Identifier (string) to locate the force to be applied in the data source.-->
				<force_identifier>grip_v</force_identifier>
				<!--Identifier (string) to locate the point to be applied in the data source.-->
				<point_identifier>grip_p</point_identifier>
				<!--Name of the data source (Storage) that will supply the force data.-->
				<data_source_name>arm26_loads.mot</data_source_name>
			</ExternalForce>
			<ExternalForce name="push">
				<!--Name of the body the force is applied to.-->
				<applied_to_body>r_humerus</applied_to_body>
				<!--Name of the body the force is expressed in (default is ground).-->
				<force_expressed_in_body>r_ulna_radius_hand</force_expressed_in_body>
				<!--Identifier (string) to locate the force to be applied in the data source.-->
				<force_identifier>push_v</force_identifier>
				<!--Name of the data source (Storage) that will supply the force data.-->
				<data_source_name>arm26_loads.mot</data_source_name>
			</ExternalForce>
			<ExternalForce name="twist">
				<!--Name of the body the force is applied to.-->
				<applied_to_body>r_humerus</applied_to_body>
				<!--Name of the body the force is expressed in (default is ground).-->
				<force_expressed_in_body>ground</force_expressed_in_body>
				<!--Identifier (string) to locate the torque to be applied in the data source.-->
				<torque_identifier>twist_</torque_identifier>
				<!--Name of the data source (Storage) that will supply the force data.-->
				<data_source_name>arm26_loads.mot</data_source_name>
			</ExternalForce>
		</objects>
		<groups />
		<!--Storage file (.sto) containing (3) components of force and/or torque and point of application.Note: this file overrides the data source specified by the individual external forces if specified.-->
		<datafile>arm26_loads.mot</datafile>
	</ExternalLoads>
</OpenSimDocument>
