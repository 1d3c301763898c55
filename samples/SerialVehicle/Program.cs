// Drives a motor controller on a serial port: SerialVehicle PORT [SPEED_MM_S] [SECONDS] [BAUD] [WATCHDOG_MS]
// Prints "driving" once the first command went out, "done" at the end. The serial tests kill it
// while it drives, to show that the controller's own timeout stops the motor.
using System.Globalization;
using Clumsy.Serial;
using ClumsyCore;
using SerialVehicle;

if (args.Length is < 1 or > 5)
{
    Console.Error.WriteLine("usage: SerialVehicle PORT [SPEED_MM_S=300] [SECONDS=10] [BAUD=115200] [WATCHDOG_MS=DriveTaskTimeout]");
    return 2;
}

double speed = args.Length > 1 ? double.Parse(args[1], CultureInfo.InvariantCulture) : 300;
double seconds = args.Length > 2 ? double.Parse(args[2], CultureInfo.InvariantCulture) : 10;
int baud = args.Length > 3 ? int.Parse(args[3], CultureInfo.InvariantCulture) : 115_200;

// Declared first, so disposed last: the pilot's own stop reaches the motor before the port closes.
using var motor = new SerialMotorController(args[0], baud);
using var pilot = new SerialPilot();
if (args.Length > 4)
{
    pilot.Timeout = TimeSpan.FromMilliseconds(int.Parse(args[4], CultureInfo.InvariantCulture)); // e.g. for a cold start on a loaded machine
}

pilot.DObject.AttachOutput(motor);

DriveTask.WaitDriveTask(pilot.Cruise(speed, TimeSpan.FromSeconds(seconds), () => Console.WriteLine("driving")));
Console.WriteLine($"done: {motor.FramesSent} frames ({motor.KeepAlivesSent} keep-alives), {motor.AcksReceived} acks, {motor.ErrorsReceived} errors");
return 0;
